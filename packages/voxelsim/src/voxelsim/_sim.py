"""The public simulator: many independent worlds, one batched step call."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numba
import numpy as np
from numpy.typing import ArrayLike

from voxelsim import _kernels
from voxelsim._build import WorldModel, WorldObject, build_world
from voxelsim._jit import slp
from voxelsim._orientation import orientation
from voxelsim._pack import new_state, pack

_WHICH = ("current", "previous", "initial")


class Simulator:
    """B independent worlds (different bodies and tasks allowed) stepped together.

    Args:
        worlds: Each entry is a :class:`WorldModel` or a sequence of :class:`WorldObject`.
        lanes: Step worlds of identical topology (the envs of one body) in lane groups of up
            to four, whose RK4 runs in packed vector instructions. The numbers are the same
            bit for bit either way; False is for comparisons.

    One :meth:`step` advances every world by one env step (30 RK4 substeps of 1e-4 s) in a
    single numba call; observations read snapshots (current, previous, initial step).
    """

    def __init__(
        self, worlds: Sequence[WorldModel | Sequence[WorldObject]], lanes: bool = True
    ) -> None:
        models = [w if isinstance(w, WorldModel) else build_world(w) for w in worlds]
        if not models:
            raise ValueError("a Simulator needs at least one world")
        self.models: tuple[WorldModel, ...] = tuple(models)
        self._topo = pack(models, lanes)
        self._state = new_state(models, self._topo)
        self.n_actuators = np.array([m.n_actuators for m in models], dtype=np.int64)
        self._unstable = np.zeros(len(models), dtype=bool)
        self._all = np.ones(len(models), dtype=bool)
        self._pt0 = self._topo.w_pt[:-1]
        # the step kernel only ever sees these buffers, so its entry point is resolved once
        self._act = np.zeros((len(models), self.max_actuators))
        self._active = np.ones(len(models), dtype=bool)
        self._step_kernel: Callable | None = None

    @property
    def n_worlds(self) -> int:
        return len(self.models)

    @property
    def max_actuators(self) -> int:
        return int(self.n_actuators.max(initial=0))

    @property
    def steps(self) -> np.ndarray:
        """Step counter of each world since its last reset, shape ``(B,)``."""
        return self._state.steps.copy()

    def step(self, actions: ArrayLike, active: ArrayLike | None = None) -> np.ndarray:
        """Advance the worlds by one env step.

        Args:
            actions: ``(B, max_actuators)`` target length fractions, one per actuator cell in
                row-major order (robots in load order); entries past a world's actuator count
                are ignored. Values are clipped to [0.6, 1.6]; float64 reaches the engine as is.
            active: Optional ``(B,)`` bool mask; worlds not active are left untouched.

        Returns:
            ``(B,)`` bool: the world's step was unstable (physics §5.6); its snapshot and step
            counter did not advance, and the caller should reset it.

        Raises:
            ValueError: wrong shape, or a non-finite action for an existing actuator.
        """
        act = np.asarray(actions, dtype=np.float64)
        expected = (self.n_worlds, self.max_actuators)
        if act.shape != expected:
            raise ValueError(
                f"actions must have shape {expected} (worlds, max actuators), got {act.shape}"
            )
        self._act[...] = act
        mask = self._all
        if active is not None:
            self._active[...] = self._mask(active, "active")
            mask = self._active
        args = (self._topo, self._state, self._act, mask, self._unstable)
        if self._step_kernel is None:
            self._step_kernel = _step_entry(args)
        bad = self._step_kernel(*args)  # checks actions (padding may be NaN) before stepping
        if bad >= 0:
            w, i = divmod(bad, self.max_actuators)
            raise ValueError(
                f"actions must be finite, got {act[w, i]} for world {w}, actuator {i}"
            )
        return self._unstable.copy()

    def reset(self, mask: ArrayLike | None = None) -> None:
        """Restore the worlds in ``mask`` (default: all) to their initial state."""
        m = self._all if mask is None else self._mask(mask, "mask")
        _kernels.reset_worlds(self._topo, self._state, m)

    def restore(self, world: int, positions: ArrayLike, velocities: ArrayLike, steps: int) -> None:
        """Put ``world`` back into a state it had: its points at ``positions`` with RK4
        velocities ``velocities`` (a :meth:`snapshot` taken earlier, ``(n, 2)`` each), as its
        current and previous snapshot, and its step counter at ``steps``. Stepping on from
        there gives the numbers the world gave the first time (EvoGym's ``revert``)."""
        rows = self._range(world, None)
        n = rows.stop - rows.start
        pos = np.ascontiguousarray(positions, dtype=np.float64)
        vel = np.ascontiguousarray(velocities, dtype=np.float64)
        for name, arr in (("positions", pos), ("velocities", vel)):
            if arr.shape != (n, 2):
                raise ValueError(f"{name} must have shape ({n}, 2), world {world}'s points, "
                                 f"got {arr.shape}")  # fmt: skip
            if not np.isfinite(arr).all():
                raise ValueError(f"{name} must be finite")
        if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 0:
            raise ValueError(f"steps must be a count of steps (an int >= 0), got {steps!r}")
        _kernels.restore_world(self._topo, self._state, world, pos, vel, int(steps))

    def set_layout(self, world: int, model: WorldModel | Sequence[WorldObject]) -> None:
        """Move ``world``'s objects to where ``model`` has them, for its next :meth:`reset`.

        ``model`` must be the same world with objects at other cells (same objects, shapes,
        materials and connections): a task that redraws its layout at every reset (Catcher's
        package and pegs) changes the initial positions, the grid placement of its objects
        and the cached boxes of fixed cells, and nothing else has to be packed again. The
        world keeps running from its current state until it is reset.
        """
        new = model if isinstance(model, WorldModel) else build_world(model)
        old = self.models[world] if 0 <= world < self.n_worlds else None
        if old is None:
            raise IndexError(f"world {world} out of range 0..{self.n_worlds - 1}")
        same = (
            [(o.name, o.structure.shape) for o in old.objects]
            == [(o.name, o.structure.shape) for o in new.objects]
            and np.array_equal(old.spring_ab, new.spring_ab)
            and np.array_equal(old.cell_material, new.cell_material)
            and np.array_equal(old.fixed, new.fixed)
            and np.array_equal(old.rest0, new.rest0)
        )
        if not same:
            raise ValueError(
                f"set_layout: the new world {world} differs from the old in more than the "
                "positions of its objects (objects, shapes, materials or connections)"
            )
        topo, st = self._topo, self._state
        p0, p1 = int(self._pt0[world]), int(self._pt0[world]) + new.n_points
        c0 = sum(m.cell_material.shape[0] for m in self.models[:world])
        n_cells = new.cell_material.shape[0]
        corners = topo.cell_corners[c0 : c0 + n_cells]
        st.init_pos[p0:p1] = new.pos0
        st.stage[p0:p1, :2] = new.pos0  # points that never move keep stage x = x
        pts = st.init_pos[corners]
        st.boxes[c0 : c0 + n_cells] = np.stack(
            [pts[..., 0].min(1), pts[..., 0].max(1), pts[..., 1].min(1), pts[..., 1].max(1)], 1
        )
        o0 = int(topo.w_obj[world])
        for k, info in enumerate(new.objects):
            o = o0 + k
            topo.obj_gx[o], topo.obj_gy[o] = info.x, info.y
            if topo.obj_static[o]:
                surf = topo.surf_cells[topo.obj_surf[o] : topo.obj_surf[o + 1]]
                xy = st.init_pos[topo.cell_corners[surf]].reshape(-1, 2)
                topo.obj_box[o] = (xy[:, 0].min(), xy[:, 0].max(), xy[:, 1].min(), xy[:, 1].max())
        models = list(self.models)
        models[world] = new
        self.models = tuple(models)

    def _mask(self, mask: ArrayLike, name: str) -> np.ndarray:
        arr = np.asarray(mask)
        if arr.shape != (self.n_worlds,) or arr.dtype != bool:
            raise ValueError(
                f"{name} must be a bool array of shape ({self.n_worlds},), "
                f"got {arr.dtype} {arr.shape}"
            )
        return np.ascontiguousarray(arr)

    # -- state access (physics §6): snapshots, not the live state
    def _range(self, world: int, name: str | None) -> slice:
        if not 0 <= world < self.n_worlds:
            raise IndexError(f"world {world} out of range 0..{self.n_worlds - 1}")
        off = int(self._pt0[world])
        model = self.models[world]
        if name is None:
            return slice(off, off + model.n_points)
        info = model.object(name)
        return slice(off + info.points.start, off + info.points.stop)

    def _pick(self, which: str, pos: bool) -> np.ndarray:
        st = self._state
        if which == "current":
            return st.snap_pos if pos else st.snap_vel
        if which == "previous":
            return st.prev_pos if pos else st.prev_vel
        if which == "initial":
            return st.init_pos if pos else np.zeros_like(st.init_pos)
        raise ValueError(f"which must be one of {_WHICH}, got {which!r}")

    def object_slice(self, world: int, name: str | None = None) -> slice:
        """Rows of object ``name`` of ``world`` in the arrays of :meth:`snapshot`."""
        return self._range(world, name)

    def snapshot(self, which: str = "current") -> tuple[np.ndarray, np.ndarray]:
        """Read-only views ``(positions, velocities)`` of all points of all worlds, ``(P, 2)``.

        Index them with :meth:`object_slice`; they change in place at the next step.
        """
        pos, vel = self._pick(which, True), self._pick(which, False)
        pos, vel = pos.view(), vel.view()
        pos.flags.writeable = vel.flags.writeable = False
        return pos, vel

    def positions(self, world: int, name: str | None = None, which: str = "current") -> np.ndarray:
        """Point positions ``(n, 2)`` of object ``name`` (all points if None) at a snapshot."""
        return self._pick(which, True)[self._range(world, name)].copy()

    def velocities(
        self, world: int, name: str | None = None, which: str = "current"
    ) -> np.ndarray:
        """Integrated (RK4) point velocities ``(n, 2)`` at a snapshot."""
        return self._pick(which, False)[self._range(world, name)].copy()

    def com(self, world: int, name: str, which: str = "current") -> np.ndarray:
        """Centre of mass ``(2,)`` of an object: the plain mean of its points (unit masses)."""
        return self._pick(which, True)[self._range(world, name)].mean(axis=0)

    def com_velocity(self, world: int, name: str, which: str = "current") -> np.ndarray:
        """Mean integrated velocity ``(2,)`` of an object's points."""
        return self._pick(which, False)[self._range(world, name)].mean(axis=0)

    def orientation(self, world: int, name: str) -> float:
        """Rotation of an object since step 0 in [0, 2 pi], counter-clockwise (physics §6)."""
        return orientation(self.positions(world, name), self.positions(world, name, "initial"))


def _step_entry(args: tuple) -> Callable:
    """The step's compiled code for the types of ``args`` (topology, state, actions, active,
    unstable): ``step_serial`` while numba runs one thread, else ``step_batch``, each compiled
    (or loaded from cache) on its first use, with the group steppers compiled first and their
    addresses handed to it (see ``step_batch``).

    Calling the compiled code directly skips numba's per-call type dispatch, which costs
    ~7 us for the ~70 arrays of a batch (a third of a small world's per-step overhead); the
    caller must pass arguments of exactly these types.
    """
    lanes, world = _kernels._step_lanes, _kernels._step_world
    if not isinstance(lanes, numba.core.registry.CPUDispatcher):  # NUMBA_DISABLE_JIT=1
        return lambda *step_args: _kernels.step_serial(*step_args, lanes, world)
    topo, state, actions, active, unstable = (numba.typeof(a) for a in args)
    # the group index unsigned, as everywhere an index comes from an array (see _kernels)
    lanes_sig = (topo, state, numba.types.uint64, actions, active, unstable)
    world_sig = (topo, state, numba.types.int64, actions.copy(ndim=1, layout="C"))
    step_sig = (topo, state, actions, active, unstable, numba.types.int64, numba.types.int64)
    with slp():
        addresses = tuple(
            _compiled_address(kernel, sig)
            for kernel, sig in ((lanes, lanes_sig), (world, world_sig))
        )
    entries: dict[bool, Callable] = {}

    def entry(serial: bool) -> Callable:
        kernel = _kernels.step_serial if serial else _kernels.step_batch
        kernel.compile(step_sig)
        return kernel.get_overload(step_sig)

    def step(*step_args):
        serial = numba.get_num_threads() == 1
        compiled = entries.get(serial)
        if compiled is None:
            compiled = entries[serial] = entry(serial)
        return compiled(*step_args, *addresses)

    return step


def _compiled_address(dispatcher, sig: tuple) -> int:
    """Compile ``dispatcher`` for ``sig`` (or load it from cache); the address of its code in
    numba's calling convention, which ``voxelsim._jit.call_*_stepper`` calls."""
    dispatcher.compile(sig)
    compiled = dispatcher.overloads[sig]
    return compiled.library.get_pointer_to_function(compiled.fndesc.llvm_func_name)
