"""A fingerprint of the source code that results depend on."""
from __future__ import annotations

import hashlib
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]
RESULT_PACKAGES = ("physics", "simulation", "analysis")
"""The subpackages whose code decides a simulated or measured number."""


def source_fingerprint(packages=RESULT_PACKAGES, extra=()) -> str:
    """sha1 (12 hex digits) of every ``.py`` file of ``packages`` (in path order) and of the files
    ``extra``. It changes with any edit to a kernel, so it can key stored results and caches."""
    h = hashlib.sha1()
    for name in packages:
        for path in sorted((PACKAGE / name).rglob("*.py")):
            h.update(path.relative_to(PACKAGE).as_posix().encode())
            h.update(path.read_bytes())
    for path in extra:
        h.update(Path(path).read_bytes())
    return h.hexdigest()[:12]
