"""Open a report in headless Chromium and read back, from the DOM after layout, whether its
formulas are laid out as math and its images load."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

CHECK = """
<script>
window.addEventListener('load', () => {
  const box = e => e.getBoundingClientRect();
  const maths = [...document.querySelectorAll('math')];
  const subs = [...document.querySelectorAll('msub')];
  const fracs = [...document.querySelectorAll('mfrac')];
  const imgs = [...document.images];
  const out = {
    math: maths.length,
    mathml: maths.filter(m => typeof MathMLElement !== 'undefined' && m instanceof MathMLElement).length,
    laid_out: maths.filter(m => box(m).width > 0 && box(m).height > 0).length,
    msub: subs.length,
    sub_lowered: subs.filter(s => box(s.children[1]).bottom > box(s.children[0]).bottom + 0.5).length,
    mfrac: fracs.length,
    stacked: fracs.filter(f => box(f.children[0]).bottom <= box(f.children[1]).top + 1).length,
    img: imgs.length,
    loaded: imgs.filter(i => i.complete && i.naturalWidth > 0).length,
    gif: imgs.filter(i => i.src.startsWith('data:image/gif') && i.naturalWidth > 0).length,
    tables: document.querySelectorAll('table').length,
  };
  const pre = document.createElement('pre');
  pre.id = 'robodyn-check';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>
"""


def chromium() -> str | None:
    """The headless browser: Debian's ``chromium`` (or another Chromium build on PATH)."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


needs_browser = pytest.mark.skipif(chromium() is None, reason="no Chromium (apt-get install chromium)")


def browser_check(html: Path, tmp_path: Path) -> dict[str, Any]:
    """Load a copy of ``html`` with the check script in headless Chromium (no network needed:
    everything is in the page) and return the numbers the script counted."""
    page = html.read_text(encoding="utf-8")
    probe = tmp_path / "probe.html"
    probe.write_text(page.replace("</body>", CHECK + "</body>"), encoding="utf-8")
    proc = subprocess.run(
        [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-extensions",
         "--disable-quic", "--disable-background-networking", "--disable-component-update", "--disable-sync",
         f"--user-data-dir={tmp_path / 'chromium-profile'}", "--virtual-time-budget=20000", "--dump-dom",
         probe.as_uri()],
        capture_output=True, text=True, timeout=120, check=False)
    m = re.search(r'<pre id="robodyn-check">(.*?)</pre>', proc.stdout, flags=re.S)
    assert m, f"Chromium gave no result (exit {proc.returncode}): {proc.stderr[-2000:]}"
    return json.loads(m.group(1).replace("&quot;", '"'))
