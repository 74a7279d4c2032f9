"""The ``robodyn`` command line: a thin layer over the public API."""
