"""A naive reference stepper written from docs/physics.md (§3-5), in plain Python and numpy.

Obviously correct and slow: every point, spring and surface-cell pair is visited in the order
physics.md gives, with no pruning, no fixed-point shortcuts and no broad phase. The fast numba
kernels are tested equal to it. Only the model builder is shared with the package.
"""

from __future__ import annotations

import math

import numpy as np

from voxelsim import constants as K
from voxelsim._build import BOTTOM, LEFT, RIGHT, TOP, WorldModel

# the two sides of a cell that meet at each corner (TL, TR, BL, BR)
CORNER_SIDES = ((TOP, LEFT), (TOP, RIGHT), (BOTTOM, LEFT), (BOTTOM, RIGHT))


def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


class ReferenceWorld:
    """One world stepped literally by the spec."""

    def __init__(self, model: WorldModel):
        self.m = model
        self.x = model.pos0.copy()
        self.v = np.zeros_like(self.x)
        self.x_last = self.x.copy()
        self.u = np.zeros_like(self.x)
        self.goal = model.rest0.copy()
        self.rest = model.rest0.copy()
        self.steps = 0
        self.snap_x = self.x.copy()
        self.snap_v = self.v.copy()
        self.surface_cells = [
            [
                c
                for c in range(len(model.cell_material))
                if model.cell_object[c] == o and model.cell_surface[c].any()
            ]
            for o in range(len(model.objects))
        ]

    # -- actuation (physics §4)
    def set_action(self, action):
        m = self.m
        action = np.clip(np.asarray(action, dtype=np.float64), K.ACTION_MIN, K.ACTION_MAX)
        total = np.zeros(m.n_springs)
        count = np.zeros(m.n_springs)
        for i, (s1, s2) in enumerate(m.act_springs):
            for s in (s1, s2):
                total[s] += action[i]
                count[s] += 1
        self.goal = m.rest0.copy()
        touched = count > 0
        self.goal[touched] = m.rest0[touched] * (total[touched] / count[touched])

    # -- forces (physics §3.2)
    def force(self, x, v, C):
        m = self.m
        a, b = m.spring_ab[:, 0], m.spring_ab[:, 1]
        dx = x[a] - x[b]
        d = np.sqrt(dx[:, 0] * dx[:, 0] + dx[:, 1] * dx[:, 1])
        f = ((d - self.rest) * m.stiffness / d)[:, None] * dx
        # accumulate spring by spring, a-side then b-side (np.add.at applies in index order)
        idx = np.stack([a, b], axis=1).ravel()
        F = np.zeros_like(x)
        np.add.at(F, idx, np.stack([-f, f], axis=1).reshape(-1, 2))
        F = F + (-K.DRAG) * v
        F[:, 1] -= K.GRAVITY * K.MASS
        F = F + C
        for p in range(len(x)):
            if x[p, 1] < 0.0:
                N = -K.K_PLANE * x[p, 1]
                F[p, 1] += N
                F[p, 0] += -K.PLANE_FRICTION * N * math.tanh(K.PLANE_TANH * N * v[p, 0])
        return F

    # -- contact (physics §5)
    def inside(self, p, ref):
        TLp, TRp, BLp, BRp = (self.x[i] - p for i in self.m.cell_corners[ref])
        a, b, c = cross(TLp, TRp), cross(TRp, BRp), cross(BRp, TLp)
        if c * a >= 0 and c * b >= 0:
            return True
        d, e = cross(TLp, BLp), cross(BLp, BRp)
        return c * d >= 0 and c * e >= 0

    def intersects(self, P1, P2, Q1, Q2):
        d1, d2 = P2 - P1, Q2 - Q1
        det = d2[0] * d1[1] - d1[0] * d2[1]
        if abs(det) < K.PARALLEL_EPS:
            return False
        w = Q1 - P1
        t = (-d2[1] * w[0] + d2[0] * w[1]) / det
        s = (-d1[1] * w[0] + d1[0] * w[1]) / det
        return 0.0 <= t <= 1.0 and 0.0 <= s <= 1.0

    def resolve(self, main, ref, C):
        m, x, u = self.m, self.x, self.u
        ref_pts = m.cell_corners[ref]
        for corner, p in enumerate(m.cell_corners[main]):
            if p in ref_pts or not self.inside(x[p], ref):
                continue
            best, best_dist = -1, 0.0
            for side in (TOP, RIGHT, BOTTOM, LEFT):
                if not m.cell_surface[ref, side]:
                    continue
                qa, qb = m.cell_side_ends[ref, side]
                hit = False
                for ms in CORNER_SIDES[corner]:
                    pa, pb = m.cell_side_ends[main, ms]
                    hit = hit or self.intersects(x[pa], x[pb], x[qa], x[qb])
                if not hit:
                    continue
                e = x[qb] - x[qa]
                length = math.sqrt(e[0] * e[0] + e[1] * e[1])
                dist = K.FAR if length < K.SHORT_SIDE else abs(cross(e, x[p] - x[qa])) / length
                if best < 0 or dist < best_dist:
                    best, best_dist = side, dist
            if best < 0:
                continue
            qa, qb = m.cell_side_ends[ref, best]
            e = x[qb] - x[qa]
            n = np.array([-e[1], e[0]])
            nn = math.sqrt(n[0] * n[0] + n[1] * n[1])
            if nn > 0:
                n = n / nn
            Fn = n * (K.K_CONTACT * (K.CONTACT_OFFSET + best_dist))
            Dp = -K.CONTACT_DAMP * (n[0] * u[p, 0] + n[1] * u[p, 1]) * n
            Da = K.CONTACT_DAMP * (n[0] * u[qa, 0] + n[1] * u[qa, 1]) * n
            Db = K.CONTACT_DAMP * (n[0] * u[qb, 0] + n[1] * u[qb, 1]) * n
            C[p] += Fn + Dp
            C[qa] -= Fn / 2 + Da / 2
            C[qb] -= Fn / 2 + Db / 2
            t = np.array([-n[1], n[0]])
            vt = t[0] * u[p, 0] + t[1] * u[p, 1]
            if vt < 0:
                t, vt = -t, -vt
            fn = math.sqrt(Fn[0] * Fn[0] + Fn[1] * Fn[1])
            mu_fn = K.FRICTION_COEF * fn
            Ff = -K.FRICTION_CONST * mu_fn * math.tanh(vt / mu_fn) * t
            C[p] += Ff
            C[qa] -= Ff / 2
            C[qb] -= Ff / 2

    def contacts(self):
        """Collision forces and per-robot overlap counts from the current state (physics §5)."""
        m = self.m
        C = np.zeros_like(self.x)
        cells = np.arange(len(m.cell_material))
        pts = self.x[m.cell_corners]  # (N, 4, 2)
        lo, hi = pts.min(axis=1), pts.max(axis=1)
        # closed-interval box overlap of every pair of cells (filtered by surface below)
        touch = ~(
            (hi[:, None, 0] < lo[None, :, 0])
            | (hi[None, :, 0] < lo[:, None, 0])
            | (hi[:, None, 1] < lo[None, :, 1])
            | (hi[None, :, 1] < lo[:, None, 1])
        )
        unstable = False
        n_obj = len(m.objects)
        for i in range(n_obj):
            count = 0
            for j in range(i, n_obj):
                for A in self.surface_cells[i]:
                    for B in cells[touch[A]]:
                        if B == A or m.cell_object[B] != j or not m.cell_surface[B].any():
                            continue
                        self.resolve(A, B, C)
                        self.resolve(B, A, C)
                        if i == j:
                            ra, ca = m.cell_rc[A]
                            rb, cb = m.cell_rc[B]
                            if abs(ra - rb) > 1 or abs(ca - cb) > 1:
                                count += 1
            if m.objects[i].is_robot and count > len(self.surface_cells[i]):
                unstable = True
        return C, unstable

    # -- one substep (physics §3.2) and one step (physics §3.1)
    def substep(self):
        m = self.m
        C, unstable = self.contacts()
        a, b = m.spring_ab[:, 0], m.spring_ab[:, 1]
        dx = self.x[a] - self.x[b]
        d = np.sqrt(dx[:, 0] * dx[:, 0] + dx[:, 1] * dx[:, 1])
        self.rest = d + K.RELAX * (self.goal - d)
        x, v, dt = self.x, self.v, K.DT
        k1x, k1v = dt * v, dt * (self.force(x, v, C) / K.MASS)
        k2x = dt * (v + k1v / 2)
        k2v = dt * (self.force(x + k1x / 2, v + k1v / 2, C) / K.MASS)
        k3x = dt * (v + k2v / 2)
        k3v = dt * (self.force(x + k2x / 2, v + k2v / 2, C) / K.MASS)
        k4x = dt * (v + k3v)
        k4v = dt * (self.force(x + k3x, v + k3v, C) / K.MASS)
        inc_x = (k1x + 2 * k2x + 2 * k3x + k4x) / 6
        inc_v = (k1v + 2 * k2v + 2 * k3v + k4v) / 6
        inc_x[m.fixed] = 0.0
        inc_v[m.fixed] = 0.0
        self.x = x + inc_x
        self.v = v + inc_v
        self.project()
        self.u = (self.x - self.x_last) / dt
        self.x_last = self.x.copy()
        return unstable

    @staticmethod
    def correction(x, a, b, L0, hi, lo):
        """The projection vector c of physics §3.4 for one edge, or None inside the bounds."""
        dx = x[a] - x[b]
        d = math.sqrt(dx[0] * dx[0] + dx[1] * dx[1])
        if d / L0 > hi:
            return dx * ((d - hi * L0) / (2 * d))
        if d / L0 < lo:
            return dx * ((d - lo * L0) / (2 * d))
        return None

    def project(self):
        m, x = self.m, self.x
        delta = np.zeros_like(x)
        for s in range(m.n_springs):  # pass A: all springs from the same positions
            a, b = m.spring_ab[s]
            c = self.correction(x, a, b, m.rest0[s], K.STRETCH_HI, K.STRETCH_LO)
            if c is None:
                continue
            if not m.fixed[a]:
                delta[a] -= K.STRETCH_CORR * c
            if not m.fixed[b]:
                delta[b] += K.STRETCH_CORR * c
        self.x = x + delta
        x = self.x
        for cell in range(len(m.cell_material)):  # pass B: rigid sides, Gauss-Seidel
            if m.cell_material[cell] != K.RIGID:
                continue
            for side in (TOP, RIGHT, BOTTOM, LEFT):
                s = m.cell_sides[cell, side]
                a, b = m.spring_ab[s]
                c = self.correction(x, a, b, m.rest0[s], K.RIGID_HI, K.RIGID_LO)
                if c is not None:
                    x[a] -= K.RIGID_CORR * c
                    x[b] += K.RIGID_CORR * c

    def step(self, action) -> bool:
        """One env step; returns True if it was unstable (then no snapshot is stored)."""
        self.set_action(action)
        for _ in range(K.SUBSTEPS):
            if self.substep():
                return True
        self.steps += 1
        self.snap_x, self.snap_v = self.x.copy(), self.v.copy()
        return False
