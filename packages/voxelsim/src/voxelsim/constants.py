"""Physical constants of the EvoGym model (physics §1), exact values."""

import math

EMPTY, RIGID, SOFT, H_ACT, V_ACT, FIXED = 0, 1, 2, 3, 4, 5
MATERIALS = (EMPTY, RIGID, SOFT, H_ACT, V_ACT, FIXED)
# How every picture of the toolkit draws each material (sRGB, EvoGym-like): white for empty.
MATERIAL_COLORS = {
    EMPTY: (255, 255, 255),
    RIGID: (38, 38, 38),
    SOFT: (189, 189, 189),
    H_ACT: (254, 158, 68),
    V_ACT: (134, 183, 232),
    FIXED: (90, 75, 65),
}

CELL = 0.1  # voxel edge, simulator units
SIDE_REST = 0.1
DIAG_REST = math.sqrt(0.1 * 0.1 + 0.1 * 0.1)
MASS = 1.0
GRAVITY = 110.0
DRAG = 0.1
DT = 1e-4
SUBSTEPS = 30

K_RIGID_SIDE = 3e8 / 3.5
K_RIGID_DIAG = K_RIGID_SIDE / 2.0
K_ACT_SIDE = 3e8 / 5.0
K_ACT_DIAG = K_ACT_SIDE / 2.0
K_SOFT_SIDE = 3e8 / 6.0
K_SOFT_DIAG = K_SOFT_SIDE / 4.0

RELAX = 0.006  # rest-length relaxation factor (physics §3.2)
STRETCH_HI, STRETCH_LO, STRETCH_CORR = 1.25, 0.75, 0.8  # projection pass A (physics §3.4)
RIGID_HI, RIGID_LO, RIGID_CORR = 1.03, 0.97, 0.5  # projection pass B, rigid sides

K_CONTACT = 300000.0 * 7.0
CONTACT_OFFSET = 0.005
CONTACT_DAMP = 140.0
FRICTION_CONST = 150.0 * 8.0
FRICTION_COEF = 0.2
PARALLEL_EPS = 1e-4
SHORT_SIDE = 1e-6
FAR = 1000.0

K_PLANE = 2000000.0 * 7.0
PLANE_FRICTION = 2.0
PLANE_TANH = 0.2

ACTION_MIN, ACTION_MAX = 0.6, 1.6
