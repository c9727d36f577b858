"""The one set of numba options every kernel is compiled with.

``kernel`` is ``numba.njit`` with ``cache=True`` (compiled once per machine, kept next to the
source) and ``error_model="numpy"``: a division by zero gives inf or NaN, which the integrators'
health checks turn into a status, instead of raising inside compiled code (numba's default "python"
model raises ZeroDivisionError, which surfaces as a SystemError from the dispatcher).
``row_barrier`` keeps LLVM's loop vectoriser off the batched kernel's loops over rows.
"""
from functools import partial

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

kernel = partial(njit, cache=True, error_model="numpy")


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
