"""The one set of numba options every kernel is compiled with.

``kernel`` is ``numba.njit`` with ``cache=True`` (compiled once per machine, kept next to the
source) and ``error_model="numpy"``: a division by zero gives inf or NaN, which the integrators'
health checks turn into a status, instead of raising inside compiled code (numba's default "python"
model raises ZeroDivisionError, which surfaces as a SystemError from the dispatcher).
``row_barrier`` keeps LLVM's loop vectoriser off the batched kernel's loops over rows.

numba keys a cached function on its own source file only, but a kernel inlines and calls kernels
of the other files here (batched.py runs implicit.py's start step; a constant of implicit.py is
compiled into batched.py's code): after a change to one file, the caches of the others would run
the old code. :func:`refresh_cache` therefore drops every cached kernel of this folder whenever
the digest of its sources changes (checked once, when this module is imported).
"""
import hashlib
import os
from functools import partial
from pathlib import Path

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

kernel = partial(njit, cache=True, error_model="numpy")

CACHE_STAMP = "kernel-sources.sha256"


def refresh_cache(folder: Path) -> bool:
    """Remove numba's cache files (.nbi, .nbc) in folder/__pycache__ if the digest of folder/*.py
    differs from the one recorded there with them; record the new digest. Returns whether it
    removed anything. A folder that cannot be written (an installed read-only copy) is left alone."""
    digest = hashlib.sha256()
    for source in sorted(folder.glob("*.py")):
        digest.update(source.name.encode() + b"\0" + source.read_bytes())
    cache = folder / "__pycache__"
    stamp = cache / CACHE_STAMP
    try:
        if stamp.is_file() and stamp.read_text() == digest.hexdigest():
            return False
        removed = False
        for stale in (*cache.glob("*.nbi"), *cache.glob("*.nbc")):
            stale.unlink(missing_ok=True)
            removed = True
        cache.mkdir(exist_ok=True)
        tmp = cache / f"{CACHE_STAMP}.{os.getpid()}"
        tmp.write_text(digest.hexdigest())
        tmp.replace(stamp)                 # atomic: a parallel import reads the old or the new digest
        return removed
    except OSError:
        return False


refresh_cache(Path(__file__).resolve().parent)


@intrinsic
def row_barrier(typingctx):
    """An empty instruction with side effects, the last statement of a loop over rows (or beads)
    whose iterations are independent: LLVM neither vectorises a loop across it nor moves memory
    accesses over it. Without it, the loop vectoriser turns such a loop, once its inner loop over
    the W lanes is unrolled, into gathers and scatters across rows (a stride of a whole record) for
    N >= 44, at 1.25x the cost per bead of the lane-wise code (SLP vectorises each row's lane loop
    either way). It emits no machine instruction and changes no result."""
    def codegen(context, builder, signature, args):
        builder.call(ir.InlineAsm(ir.FunctionType(ir.VoidType(), []), "", "", side_effect=True), [])
        return context.get_dummy_value()
    return types.void(), codegen
