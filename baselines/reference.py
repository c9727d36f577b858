"""A comparison table checked against the reference table, with the tolerances that hold across machines.

On one machine ``python -m baselines.compare --shipped`` reproduces ``results/comparison.csv`` bit for
bit. On another machine of the same kind the numbers move by rounding: numba compiles the kernels for
the host's CPU features (AVX2 or AVX-512, fused multiply-adds), the math library's exp and log may
round differently, and torch picks matrix kernels by CPU, which sum in another order. A rounding
difference stays a rounding difference in most episodes, but an episode whose policy sits at a
decision (a rule that switches on a threshold, a swimmer at a ridge of a landscape) can take another
branch and end elsewhere. So the check works per episode (``episodes.csv`` beside each table):

- an episode agrees when its return is within the row's relative tolerance of the reference:
  :data:`REL_PHYSICS` for the hand-made policies (physics and numpy only), :data:`REL_TORCH` for the
  rows of a trained agent (its network too);
- an episode that does not agree has **branched**. A row with branched episodes still passes when at
  most :data:`MAX_BRANCHED` of its episodes branched and its mean return lies within the reference
  row's 95 % interval; it is marked with the count;
- a row without branches must agree in every float field to its tolerance and in every count.

Every difference is listed. The check fails (the command exits 1) on a missing or extra row, a row
that branched in more than :data:`MAX_BRANCHED` of its episodes or whose mean left the interval, or a
difference beyond the tolerance in a row without branches.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

REL_PHYSICS = 1e-5
"""Relative tolerance of the hand-made policies' numbers across machines (seen: up to 8e-7, the
least-squares fits of the sensing heuristic amplifying the kernels' last bits)."""
REL_TORCH = 1e-4
"""... and of the trained agents' rows (seen: 5e-9 between two machines; torch's kernels differ more
between CPU generations, and an action's rounding enters the next beat's physics)."""
MAX_BRANCHED = 0.2
"""Largest fraction of a row's episodes that may branch (seen: 8 of 100, the landscape climber)."""
SHOWN = 10
"""Branched episodes shown per row (all are counted)."""
COUNT_FIELDS = ("episodes", "beats", "reached_30deg", "diverged", "top_reached")
HAND_MADE = ("passive", "constant", "heuristic", "sensing", "klinotaxis", "landscape", "oracle")


def _lenient(key, r: dict, n: dict, out: Check, how: str, fail_count: bool = True) -> None:
    """A branched row: its mean return must stay within the reference row's 95 % interval."""
    lo, hi, mean = float(r["return_lo"]), float(r["return_hi"]), float(n["return_mean"])
    if lo <= mean <= hi:
        out.note(f"{key}: BRANCHED {how}; mean return {mean:.6g} within the reference's interval [{lo:.6g}, {hi:.6g}]")
    else:
        out.fail(f"{key}: branched {how}, and the mean return {mean:.6g} left the reference's 95 % interval "
                 f"[{lo:.6g}, {hi:.6g}]")


def tolerance(policy: str) -> float:
    """The relative tolerance of a row (:data:`REL_PHYSICS` or :data:`REL_TORCH`)."""
    return REL_PHYSICS if policy in HAND_MADE else REL_TORCH


def _close(a: float, b: float, rel: float) -> bool:
    if math.isnan(a) and math.isnan(b):
        return True
    return abs(a - b) <= rel * max(abs(a), abs(b)) + 1e-12


@dataclass
class Check:
    """The outcome: ``ok``, and the lines that say why (every difference, each branched row)."""
    ok: bool = True
    exact: bool = True
    lines: list[str] = field(default_factory=list)
    branched: dict = field(default_factory=dict)

    def fail(self, line: str) -> None:
        self.ok = self.exact = False
        self.lines.append("FAIL " + line)

    def note(self, line: str) -> None:
        self.exact = False
        self.lines.append("     " + line)

    def message(self, reference: Path, rows: int) -> str:
        if self.exact:
            return f"every number of {reference} reproduced bit for bit ({rows} rows)"
        head = (f"{reference}: reproduced within the cross-machine tolerances ({rows} rows; branched rows: "
                f"{len(self.branched)})" if self.ok else f"{reference}: not reproduced")
        return "\n".join([head, *self.lines])


def _table(path: Path) -> dict:
    with open(path, newline="", encoding="utf-8") as fh:
        return {(r["env_id"], r["policy"]): r for r in csv.DictReader(fh)}


def _episodes(path: Path) -> dict:
    """(env_id, policy) -> {episode: return}, or {} when the file is absent."""
    if not path.exists():
        return {}
    out: dict = {}
    with open(path, newline="", encoding="utf-8") as fh:
        for r in csv.DictReader(fh):
            out.setdefault((r["env_id"], r["policy"]), {})[int(r["episode"])] = float(r["return"])
    return out


def check_table(reference: Path, path: Path, fields) -> Check:
    """Compare the table ``path`` (and the episodes.csv beside it) with ``reference`` (and its own)."""
    ref, new = _table(reference), _table(path)
    ref_eps, new_eps = _episodes(reference.with_name("episodes.csv")), _episodes(path.with_name("episodes.csv"))
    out = Check()
    for key in new:
        if key not in ref:
            out.fail(f"{key}: not in the reference")
    pooled_last = sorted(ref, key=lambda k: k[1].endswith(POOLED))
    for key in pooled_last:
        if key not in new:
            out.fail(f"{key}: missing")
            continue
        _check_row(key, ref[key], new[key], ref_eps.get(key, {}), new_eps.get(key, {}), fields, out)
    return out


POOLED = "(seeds pooled)"


def _check_row(key, r: dict, n: dict, ref_eps: dict, new_eps: dict, fields, out: Check) -> None:
    rel = tolerance(key[1])
    branched = [i for i, v in ref_eps.items() if i in new_eps and not _close(new_eps[i], v, rel)]
    episodes = max(1, len(ref_eps))
    if key[1].endswith(POOLED):      # the per-episode mean over the seeds: it branched where they did
        algo = key[1].split(" ")[0]
        seeds = sum(k for (env, p), k in out.branched.items() if env == key[0] and p.startswith(algo + " seed"))
        if seeds:
            _lenient(key, r, n, out, f"through {seeds} branched episodes of its seeds", fail_count=False)
            return
    if branched:
        out.branched[key] = len(branched)
        shown = ", ".join(f"{i}: {ref_eps[i]:.4g} -> {new_eps[i]:.4g}" for i in branched[:SHOWN])
        if len(branched) > SHOWN:
            shown += f", ... ({len(branched) - SHOWN} more)"
        if len(branched) > MAX_BRANCHED * episodes:
            out.fail(f"{key}: {len(branched)} of {episodes} episodes branched (at most {MAX_BRANCHED:.0%}): {shown}")
        else:
            _lenient(key, r, n, out, f"in {len(branched)} of {episodes} episodes ({shown})")
        return
    for f in fields:
        a, b = n.get(f), r.get(f)
        if a == b:
            continue
        if f in COUNT_FIELDS or f in ("env_id", "policy"):
            out.fail(f"{key} {f}: {a} != {b} (reference)")
            continue
        try:
            x, y = float(a), float(b)
        except (TypeError, ValueError):
            out.fail(f"{key} {f}: {a!r} != {b!r} (reference)")
            continue
        if _close(x, y, rel):
            out.note(f"{key} {f}: {a} vs {b} (reference), within {rel:g} relative")
        else:
            out.fail(f"{key} {f}: {a} != {b} (reference), beyond {rel:g} relative")
