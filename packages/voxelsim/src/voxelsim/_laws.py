"""The spring and length laws of the model (physics §3.2, §3.4), written once for every path.

The scalar stage (``_dynamics``), the relaxation fused with it and the lanes (``_lanes``) all
call these; they are small enough for LLVM to inline, so the lanes still pack four calls into
one vector operation, and each is one operation order, so every path rounds alike.
"""

from __future__ import annotations

import math

from voxelsim import constants as K
from voxelsim._jit import jit


@jit
def spring_scale(d, rest, k):
    """The force of a spring of length ``d`` on its first end is ``-scale * (dx, dy)`` and on
    its second ``+scale * (dx, dy)``, ``(dx, dy)`` pointing from the second to the first."""
    return (d - rest) * k / d


@jit
def relaxed_rest(d, goal):
    """The rest length after one relaxation toward ``goal`` from the current length ``d``."""
    return d + K.RELAX * (goal - d)


@jit
def length_correction(dx, dy, dd, L0, hi, lo):
    """The projection test of physics §3.4 for a spring of extent ``(dx, dy)``, ``dd = dx^2 +
    dy^2``, rest length ``L0`` and bounds ``hi``, ``lo``: its correction, or (0, 0, False)."""
    d = math.sqrt(dd)
    if d / L0 > hi:
        f = (d - hi * L0) / (2 * d)
    elif d / L0 < lo:
        f = (d - lo * L0) / (2 * d)
    else:
        return 0.0, 0.0, False
    return dx * f, dy * f, True
