"""Run the selected figures: one sweep over all their points, then figures, CSVs and the summary.

One run at a time per output folder (a :class:`~viscogym.utils.locks.FolderLock` on ``OUT/.lock``,
freed by the kernel if the run dies); bad options, folders and files are one-line
:class:`~viscogym.utils.validation.UsageError` s (exit status 2 on the command line)."""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from viscogym.utils.validation import UsageError
from viscogym.reproduce.sweep import SweepConfigError, default_workers, run_sweep
from viscogym.utils.locks import FolderLock, LockHeld
from viscogym.utils.paths import output_folder
from viscogym.utils.tables import format_table
from . import asymmetric, elasticity, penetration, smoke, symmetric
from .common import Check, Config, Figure
from .tasks import code_version, result_error, run_point

FIGURES: dict[str, Figure] = {f.name: f for f in symmetric.FIGURES + asymmetric.FIGURES + elasticity.FIGURES}
EXTRA: dict[str, Figure] = {f.name: f for f in (smoke.FIGURE, penetration.FIGURE)}
"""Runnable by name, not part of the default set (not results of the paper)."""
SUMMARY_COLUMNS = ("figure", "quantity", "paper", "this project", "tolerance", "agree", "note")


def select(names: list[str] | None) -> list[Figure]:
    if not names:
        return list(FIGURES.values())
    known = {**FIGURES, **EXTRA}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise UsageError(f"unknown result(s) {', '.join(unknown)}; expected some of: {', '.join(known)}")
    return [known[n] for n in dict.fromkeys(names)]


def lock_folder(out: Path) -> FolderLock:
    """The acquired lock of the output folder; a one-line UsageError naming the owner if taken."""
    lock = FolderLock(out, ".lock", what="running viscogym reproduce")
    try:
        return lock.acquire()
    except LockHeld as err:
        raise UsageError(str(err)) from None
    except OSError as err:
        raise UsageError(f"{lock.path}: cannot lock the output folder ({err.strerror})") from None


MAX_RAY_CPUS = 4096
"""Most Ray CPUs a sweep asks for."""


def reproduce(names=None, quick: bool = False, out: str | Path = "reproduce-out", backend: str = "local",
              address: str | None = None, workers: int | None = None, fresh: bool = False,
              progress: bool = True, echo=print) -> dict:
    """Reproduce the named results into ``out``; returns {"checks", "files", "sweep_s", "total_s", ...}."""
    t0 = time.perf_counter()
    if workers is not None and workers < 1:
        raise UsageError(f"--workers {workers}: expected an integer >= 1, or no --workers for all "
                         f"{default_workers()} CPUs")
    if backend == "local" and workers is not None and workers > default_workers():
        raise UsageError(f"--workers {workers}: allowed 1 to {default_workers()} (the CPUs here: one process each; "
                         "more only slow the sweep and take memory), or --backend ray on a cluster")
    if backend == "local" and address is not None:
        raise UsageError(f"--address {address}: only with --backend ray")
    if workers is not None and workers > MAX_RAY_CPUS:
        raise UsageError(f"--workers {workers}: allowed 1 to {MAX_RAY_CPUS}")
    figures = select(names)
    out = output_folder(out)
    with lock_folder(out):
        return _reproduce(figures, Config(quick=quick), out, backend, address, workers, fresh, progress, echo, t0)


def _reproduce(figures, cfg, out, backend, address, workers, fresh, progress, echo, t0) -> dict:
    cache = out / "sweep.jsonl"
    if cache.is_dir():
        raise UsageError(f"{cache}: is a directory; expected the sweep's results file (or none): move it away")
    outputs = [out / f"{fig.name}.{ext}" for fig in figures for ext in ("png", "csv")]
    outputs += [out / "summary.csv", out / "summary.md"]
    taken = next((p for p in outputs if p.is_dir()), None)
    if taken is not None:                # refused before the sweep, not after it
        raise UsageError(f"{taken}: is a directory; expected the name of an output file: move it away")
    if fresh and cache.exists():
        cache.unlink()
    spans, flat = [], []
    for fig in figures:
        pts = fig.points(cfg)
        spans.append((len(flat), len(flat) + len(pts)))
        flat += pts
    echo(f"viscogym reproduce: {len(figures)} result(s), {len(flat)} sweep points ({cfg.label}), backend {backend}"
         + (f" at {address}" if address else ""))
    code = code_version()
    try:
        results = run_sweep(run_point, [{**p, "code": code} for p in flat], results_path=cache, backend=backend,
                            workers=workers, address=address, progress=progress, desc="reproduce",
                            check=result_error)
    except SweepConfigError as err:
        raise UsageError(str(err)) from None
    sweep_s = time.perf_counter() - t0
    echo(f"sweep: {results.computed} point(s) computed, {results.reused} read from {cache}, {sweep_s:.1f} s")
    checks: list[Check] = []
    files = []
    for fig, (a, b) in zip(figures, spans):
        checks += fig.make(cfg, flat[a:b], results[a:b], out)
        files += [out / f"{fig.name}.png", out / f"{fig.name}.csv"]
        echo(f"  wrote {fig.name}.png, {fig.name}.csv  ({fig.title})")
    total_s = time.perf_counter() - t0
    summary = write_summary(out, checks, cfg, backend, results.computed, results.reused, total_s, code)
    echo("")
    echo(summary)
    return {"checks": checks, "files": files, "sweep_s": sweep_s, "total_s": total_s,
            "computed": results.computed, "reused": results.reused}


def write_summary(out: Path, checks: list[Check], cfg: Config, backend: str, computed: int, reused: int,
                  total_s: float, code: str = "") -> str:
    from .common import write_csv
    rows = [c.row() for c in checks]
    write_csv(out / "summary.csv", rows)
    agree = sum(c.agree for c in checks)
    head = (f"Reproduction of Anand, Elgeti, Gompper, 'Viscotaxis of beating flagella at surfaces': "
            f"{cfg.label}, implicit integrator at its default, backend {backend}; "
            f"code {code}; {computed} sweep points computed, {reused} reused; {total_s:.0f} s. "
            f"{agree} of {len(checks)} rows agree.")
    md = ["# Reproduction summary", "", head, "",
          "| " + " | ".join(SUMMARY_COLUMNS) + " |", "|" + "---|" * len(SUMMARY_COLUMNS)]
    for r in rows:
        md.append("| " + " | ".join(str(r[k]).replace("|", "\\|") for k in SUMMARY_COLUMNS) + " |")
    (out / "summary.md").write_text("\n".join(md) + "\n", encoding="utf-8")
    table = format_table(rows, [(k, k, None) for k in SUMMARY_COLUMNS if k != "note"], title=head)
    return table


def main_from_args(args: argparse.Namespace) -> int:
    if args.list:
        for fig in {**FIGURES, **EXTRA}.values():
            print(f"{fig.name:<20} {fig.title}")
        return 0
    res = reproduce(args.names, quick=args.quick, out=args.out, backend=args.backend, address=args.address,
                    workers=args.workers, fresh=args.fresh, progress=not args.no_progress)
    if args.strict and not all(c.agree for c in res["checks"]):
        return 1
    return 0
