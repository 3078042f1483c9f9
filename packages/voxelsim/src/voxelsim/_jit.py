"""numba options for every kernel, in one place.

``fastmath`` stays off: contraction into FMA and reassociation would change the operation order
the engine reproduces from EvoGym (spec section 11). ``error_model="numpy"`` gives IEEE results
(inf/NaN) for divisions by zero as the C++ original does, instead of raising.
"""

import numba

JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}
jit = numba.njit(**JIT)
jit_parallel = numba.njit(parallel=True, **JIT)
