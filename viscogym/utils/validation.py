"""One line from a pydantic ValidationError: the first error's key path, the value given and the rule."""
from __future__ import annotations


def first_error(err) -> str:
    """``key.path = value: message`` of the first error of the pydantic ValidationError ``err``."""
    e = err.errors()[0]
    key = ".".join(str(p) for p in e["loc"]) or "(top)"
    return f"{key} = {repr(e.get('input'))[:60]}: {e['msg']}"
