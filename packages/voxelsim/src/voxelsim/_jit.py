"""numba options for every kernel, in one place, and the cycle counter of profiling builds.

``fastmath`` stays off: contraction into FMA and reassociation would change the operation order
the engine reproduces from EvoGym (physics §11). ``error_model="numpy"`` gives IEEE results
(inf/NaN) for divisions by zero as the C++ original does, instead of raising.

``VOXELSIM_PROFILE=1`` in the environment at import makes a profiling build: the kernels add the
CPU cycles of each phase of a substep to ``State.prof`` (``benchmarks/sim_breakdown.py`` reads
it). The flag is a compile-time constant, so normal builds contain no timing code; profiling
builds are never written to numba's cache, so the two builds cannot mix.
"""

import os
from collections.abc import Iterator
from contextlib import contextmanager

import numba
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

PROFILE = os.environ.get("VOXELSIM_PROFILE", "") == "1"

JIT = {"cache": not PROFILE, "nogil": True, "fastmath": False, "error_model": "numpy"}
# The kernels below the entry points never allocate and never return an array, so they run
# without numba's reference counting (``_nrt=False``): with it, every array a call takes from
# a tuple gets an atomic incref and decref (~30 in ``_kernels._static_pairs``: 190 ns of a
# 30 ns call). Only ``jit_parallel`` entry points (and what they inline) count references.
jit = numba.njit(_nrt=False, **JIT)
jit_parallel = numba.njit(parallel=True, **JIT)
# numba-level inlining, for the phases of a substep that both step paths call once per
# substep: a call boundary passes every array of their tuples as separate arguments
jit_inline = numba.njit(inline="always", **JIT)


@intrinsic
def cycle_counter(typingctx):
    """The CPU's time-stamp counter (LLVM ``readcyclecounter``), for profiling builds."""

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = builder.module.declare_intrinsic("llvm.readcyclecounter", fnty=fnty)
        return builder.call(fn, [])

    return types.uint64(), codegen


def _call_codegen(restype):
    """Codegen of a call, in numba's calling convention, to the compiled function at the
    integer address that is the first argument; the other arguments are passed on."""

    def codegen(context, builder, signature, args):
        argtypes = signature.args[1:]
        fnty = context.call_conv.get_function_type(restype, argtypes)
        fnptr = builder.inttoptr(args[0], fnty.as_pointer())
        status, result = context.call_conv.call_function(
            builder, fnptr, restype, argtypes, args[1:]
        )
        with builder.if_then(status.is_error, likely=False):
            context.call_conv.return_status_propagate(builder, status)
        return result

    return codegen


def _call_python(stepper, *args):
    """``NUMBA_DISABLE_JIT=1``: the steppers are Python functions, passed instead of addresses."""
    return stepper(*args)


@intrinsic
def call_group_stepper(typingctx, address, topo, st, group, actions, active, unstable):
    """``_step_lanes(topo, st, group, ...)`` through its compiled address (see step_batch)."""
    return types.none(address, topo, st, group, actions, active, unstable), _call_codegen(
        types.none
    )


@intrinsic
def call_world_stepper(typingctx, address, topo, st, world, action):
    """``_step_world(topo, st, world, action)`` through its compiled address."""
    return types.boolean(address, topo, st, world, action), _call_codegen(types.boolean)


if numba.config.DISABLE_JIT:
    call_group_stepper = call_world_stepper = _call_python


@contextmanager
def slp() -> Iterator[None]:
    """Compile inside this block with LLVM's SLP vectoriser on.

    It packs the four lanes of ``voxelsim._lanes`` into vector instructions. numba turns it
    off by default (process-wide, after miscompilations reported in 2023, numba PR 8852), so
    it is switched on only while the step kernel compiles; the tests check the packed code
    against the scalar kernels and the reference stepper bit for bit.
    """
    old = numba.config.SLP_VECTORIZE
    numba.config.SLP_VECTORIZE = 1
    try:
        yield
    finally:
        numba.config.SLP_VECTORIZE = old
