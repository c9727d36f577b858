"""The one set of numba options every kernel is compiled with.

``kernel`` is ``numba.njit`` with ``cache=True`` (compiled once per machine, kept next to the
source) and ``error_model="numpy"``: a division by zero gives inf or NaN, which the integrators'
health checks turn into a status, instead of raising inside compiled code (numba's default "python"
model raises ZeroDivisionError, which surfaces as a SystemError from the dispatcher).
"""
from functools import partial

from numba import njit

kernel = partial(njit, cache=True, error_model="numpy")
