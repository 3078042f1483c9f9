"""numba options for every kernel, in one place, and the cycle counter of profiling builds.

``fastmath`` stays off: contraction into FMA and reassociation would change the operation order
the engine reproduces from EvoGym (spec section 11). ``error_model="numpy"`` gives IEEE results
(inf/NaN) for divisions by zero as the C++ original does, instead of raising.

``VOXELSIM_PROFILE=1`` in the environment at import makes a profiling build: the kernels add the
CPU cycles of each phase of a substep to ``State.prof`` (``benchmarks/sim_breakdown.py`` reads
it). The flag is a compile-time constant, so normal builds contain no timing code; profiling
builds are never written to numba's cache, so the two builds cannot mix.
"""

import os

import numba
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

PROFILE = os.environ.get("VOXELSIM_PROFILE", "") == "1"

JIT = {"cache": not PROFILE, "nogil": True, "fastmath": False, "error_model": "numpy"}
jit = numba.njit(**JIT)
jit_parallel = numba.njit(parallel=True, **JIT)


@intrinsic
def cycle_counter(typingctx):
    """The CPU's time-stamp counter (LLVM ``readcyclecounter``), for profiling builds."""

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = builder.module.declare_intrinsic("llvm.readcyclecounter", fnty=fnty)
        return builder.call(fn, [])

    return types.uint64(), codegen
