"""A report with every kind of block, for the renderer tests."""

from __future__ import annotations

import struct
import zlib

import sympy as sp

from robodyn.report import Report


def tiny_png() -> bytes:
    """A valid 1x1 grey PNG (signature, IHDR, IDAT, IEND), built here: no data file."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", 1, 1, 8, 0, 0, 0, 0)  # 1x1, 8-bit greyscale
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\x00\x80")) + chunk(b"IEND", b"")


def tiny_gif() -> bytes:
    """A valid 1x1 GIF (header, screen descriptor with a 2-colour table, one image, trailer)."""
    return (b"GIF89a" + struct.pack("<HHBBB", 1, 1, 0x80, 0, 0) + b"\x00\x00\x00\xff\xff\xff"
            + b"," + struct.pack("<HHHHB", 0, 0, 1, 1, 0) + b"\x02\x02\x44\x01\x00" + b";")


LC1, M1, Q1, QD1 = sp.symbols("lc1 m1 q1 qd1", real=True)
NAMES = {LC1: "l_{c1}", M1: "m_{1}", Q1: "q_{1}", QD1: r"\dot{q}_{1}"}


def sample_report() -> Report:
    r = Report("Pendulum & friends <test>")
    top = r.section()
    top.paragraph("An untitled section: no heading, no indent.")
    s = r.section("Model of a_pendulum | one link")
    s.paragraph("Energy T = ½ m lc² q̇² (SI units).\nSecond line with *stars* and [brackets].")
    s.preformatted("  aligned  text\n    <kept> & verbatim")
    s.table(("joint", "q", "tau"), [("1", 0.30000001, -12.5), ("2", 1.0, None)], units=("", "rad", "N·m"),
            caption="State | torque", decimals=4)
    s.formula(M1 * LC1**2 * QD1**2 / 2, lhs=sp.Symbol("T"), names=NAMES)
    s.formula(sp.Eq(sp.Symbol("g1"), 9.81 * M1 * LC1 * sp.cos(Q1), evaluate=False), names=NAMES, label="solved:")
    s.formula(sp.Matrix([[M1, 0], [0, LC1]]), lhs=sp.Symbol("M"), names=NAMES)
    s.formula(r"\tau = M(q)\,\ddot{q} + c + g")
    s.figure(tiny_png(), caption="a one-pixel figure")
    return r
