"""One-line errors: a command's usage error, one from a pydantic ValidationError, and one for a
``key=value`` override."""
from __future__ import annotations


class UsageError(ValueError):
    """A command's arguments do not fit together (one line, exit status 2)."""


def first_error(err) -> str:
    """``key.path = value: message`` of the first error of the pydantic ValidationError ``err``."""
    e = err.errors()[0]
    if not e["loc"]:                     # a rule of the whole document: its message names the keys
        return e["msg"].removeprefix("Value error, ")
    key = ".".join(str(p) for p in e["loc"])
    return f"{key} = {repr(e.get('input'))[:60]}: {e['msg']}"


def split_override(item: str, flag: str = "--set") -> tuple[str, str] | str:
    """(key, raw value) of one ``key=value`` override, or the one-line reason it is refused: no ``=``,
    an empty key, or a line break or other control character (a value parsed as a line of TOML or
    YAML would otherwise set a second key, or drop it, without a word)."""
    key, sep, raw = item.partition("=")
    if not sep or not key.strip():
        return f"{flag} {item!r}: expected key=value"
    bad = next((ch for ch in item if ord(ch) < 32 and ch != "\t" or ord(ch) == 127), None)
    if bad is not None:
        return f"{flag} {item!r}: contains the control character {bad!r}; allowed: one line (set each key with its own {flag})"
    return key.strip(), raw
