"""Whether this process may start numba's threading layer (the parallel kernels).

numba's default threading layer on Linux is GNU OpenMP, which cannot be used again in a process
forked from a parent that already started it (numba aborts the child: "fork() called from a
process already using GNU OpenMP, this is unsafe"). A fork hook records that case, and the
simulation then runs the serial kernels in that child: multiprocess vector envs, SB3's
SubprocVecEnv and process pools work with every start method (fork, spawn, forkserver). Each such
worker usually steps one swimmer, for which the serial kernel is the one used anyway.
"""
import os

import numba

_forked_from_openmp = False


def _after_fork_in_child() -> None:
    global _forked_from_openmp
    try:
        layer = numba.threading_layer()
    except ValueError:       # the parent never started a threading layer: the child may
        return
    if layer == "omp":
        _forked_from_openmp = True


os.register_at_fork(after_in_child=_after_fork_in_child)


def parallel_allowed() -> bool:
    """False in a process forked from a parent that had started GNU OpenMP."""
    return not _forked_from_openmp
