"""Output folders checked before any work is done, so a bad ``--out`` costs one line, not a run."""
from __future__ import annotations

import os
from pathlib import Path


class OutputPathError(ValueError):
    """An output folder cannot be used (one line naming the option and the path)."""


def output_folder(path: str | os.PathLike, option: str = "--out") -> Path:
    """``path`` as a folder that exists and can be written (made if missing), or OutputPathError."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise OutputPathError(f"{option} {folder}: is a file; allowed: a folder (made if it does not exist)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputPathError(f"{option} {folder}: cannot be made ({err.strerror}); allowed: a writable folder") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputPathError(f"{option} {folder}: cannot be written; allowed: a writable folder")
    return folder
