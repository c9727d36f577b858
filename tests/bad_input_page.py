"""docs/bad-input.md, generated from the tests that show its rows.

    python -m tests.bad_input_page [--write]

A row of the page is a ``@pytest.mark.bad_input(input, where, outcome, section=...)`` marker on the
test that shows it (``also=`` names further tests of the same row), so a claim without a test
cannot stand: the page is made from the markers alone (read from the test files' source, nothing
imported), and ``tests/cli/test_documented_commands.py`` fails when the page differs from what
this prints. Without ``--write`` it prints the page; with it, it rewrites docs/bad-input.md.
"""
from __future__ import annotations

import argparse
import ast
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "bad-input.md"
SECTIONS = {
    "scenes": "Scenes, overrides and the environments' arguments",
    "runs": "Simulations and long runs",
    "commands": "Commands",
    "training": "Training and agents",
    "files": "Files a user may receive, outputs, allocations",
}
"""Section key of a marker -> its heading, in the page's order."""

HEAD = """# What bad input gets

Every refusal is one line that names the parameter, the value and what is allowed. On the command
line it goes to stderr with exit status 2; in Python it is the exception named below. This page is
generated from the tests (`python -m tests.bad_input_page --write`): each row is a marker on the test
that shows it, named in the row's last column, and a test fails when the page and the markers differ.
"""

FOOT = """
## How

Agents are loaded without unpickling: only the weight tensors are read from a zip (torch's
`weights_only` loading), and the model is rebuilt from the project's own JSON next to it
(baselines/README.md). One reader serves every file a user may receive (`viscogym/utils/files.py`): a
regular file only (a FIFO, a device or a directory is refused before anything is read, and opening a
FIFO cannot hang), at most a limit of bytes whatever `stat` says, strict UTF-8, JSON and TOML nesting
and long integers as one line, `.npy` without pickles; then a strict schema per kind. One writer
serves every table and figure: a temporary file beside the target, fsynced and renamed, so a full disk
or a file-size limit is one line and leaves no partial file. The property-based suites
(`tests/reliability/test_fuzz.py`, `tests/reliability/test_rate_tables.py`,
`tests/reliability/test_file_fuzz.py`) feed every scene key, every environment argument and every
kind of file wrong types, NaN, infinities, huge and tiny values, mutations and truncations, and check
that each call either succeeds with finite outputs or raises one of the errors above in one line.
"""


@dataclass(frozen=True)
class Row:
    section: str
    input: str
    where: str
    outcome: str
    tests: tuple[str, ...]
    place: tuple[str, int]      # (file, line) of the marker, for a stable order


def _is_marker(node: ast.expr) -> bool:
    """Whether a decorator is a call of ``pytest.mark.bad_input``."""
    return (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "bad_input"
            and isinstance(node.func.value, ast.Attribute) and node.func.value.attr == "mark")


def rows_of(path: Path) -> list[Row]:
    """The rows marked in one test file."""
    rel = path.relative_to(ROOT).as_posix()
    rows = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for dec in node.decorator_list:
            if not _is_marker(dec):
                continue
            args = [ast.literal_eval(a) for a in dec.args]
            kw = {k.arg: ast.literal_eval(k.value) for k in dec.keywords}
            text = dict(zip(("input", "where", "outcome"), args), **kw)
            if kw.get("section", "scenes") not in SECTIONS:
                raise ValueError(f"{rel}:{dec.lineno}: section {kw.get('section')!r}; allowed: {', '.join(SECTIONS)}")
            rows.append(Row(kw.get("section", "scenes"), text["input"], text["where"], text["outcome"],
                            (f"{rel}::{node.name}",) + tuple(kw.get("also", ())), (rel, dec.lineno)))
    return rows


def collect_rows() -> list[Row]:
    """Every marked row of the test suite, by section, then file and line."""
    rows = [r for path in sorted((ROOT / "tests").rglob("test_*.py")) for r in rows_of(path)]
    order = list(SECTIONS)
    return sorted(rows, key=lambda r: (order.index(r.section), r.place))


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def page(rows: list[Row] | None = None) -> str:
    """The text of docs/bad-input.md made from ``rows`` (default: the test suite's markers)."""
    rows = collect_rows() if rows is None else rows
    parts = [HEAD]
    for key, title in SECTIONS.items():
        mine = [r for r in rows if r.section == key]
        if not mine:
            continue
        parts.append(f"\n## {title}\n\n| input | where | what happens | test |\n|---|---|---|---|\n")
        for r in mine:
            tests = ", ".join(f"`{t}`" for t in r.tests)
            parts.append(f"| {_cell(r.input)} | {_cell(r.where)} | {_cell(r.outcome)} | {tests} |\n")
    parts.append(FOOT)
    return "".join(parts)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help=f"rewrite {PAGE.relative_to(ROOT)}")
    args = parser.parse_args(argv)
    text = page()
    if args.write:
        PAGE.write_text(text)
        print(f"wrote {PAGE.relative_to(ROOT)} ({text.count(chr(10) + '| ') - len(SECTIONS)} rows)")
    else:
        print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
