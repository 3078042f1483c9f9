"""Physics sanity properties of the engine (issue 3)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import actions, random_body, seeds

import voxelsim as vs
from voxelsim import constants as K
from voxelsim._broad import PAIR_MARGIN, SWEEP_MIN, build_pairs

TASKS = sorted(vs.worlds.TASK_WORLDS)


def episode(sim, acts):
    """Run ``acts`` (steps, B, n) resetting unstable worlds; yield snapshots."""
    for a in acts:
        unstable = sim.step(a)
        if unstable.any():
            sim.reset(unstable)
        yield unstable


@settings(max_examples=6)
@given(seed=seeds)
def test_no_nan_over_full_episodes_with_random_bodies_and_actions(seed):
    bodies = [random_body(seed + i) for i in range(4)]
    sim = vs.Simulator([vs.worlds.TASK_WORLDS[t](b) for t, b in zip(TASKS, bodies, strict=True)])
    acts = np.random.default_rng(seed).uniform(0.6, 1.6, (500, 4, sim.max_actuators))
    for _ in episode(sim, acts):
        for w in range(sim.n_worlds):
            assert np.isfinite(sim.positions(w)).all()
            assert np.isfinite(sim.velocities(w)).all()


@settings(max_examples=5)
@given(seed=seeds, task=st.sampled_from(TASKS))
def test_identical_inputs_give_bit_identical_outputs(seed, task):
    body = random_body(seed)
    runs = []
    for _ in range(2):
        sim = vs.Simulator([vs.worlds.TASK_WORLDS[task](body)])
        for a in actions(seed, 40, sim.max_actuators):
            sim.step(a[None])
        runs.append((sim.positions(0), sim.velocities(0)))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


@settings(max_examples=5)
@given(seed=seeds)
def test_batched_equals_one_by_one(seed):
    rng = np.random.default_rng(seed)
    worlds = [
        vs.worlds.TASK_WORLDS[TASKS[rng.integers(4)]](random_body(seed + i)) for i in range(5)
    ]
    batch = vs.Simulator(worlds)
    singles = [vs.Simulator([w]) for w in worlds]
    acts = rng.uniform(0.6, 1.6, (30, 5, batch.max_actuators))
    for a in acts:
        ub = batch.step(a)
        for i, s in enumerate(singles):
            assert s.step(a[i : i + 1, : s.max_actuators])[0] == ub[i]
    for i, s in enumerate(singles):
        np.testing.assert_array_equal(batch.positions(i), s.positions(0))
        np.testing.assert_array_equal(batch.velocities(i), s.velocities(0))


@settings(max_examples=3)
@given(seed=seeds)
def test_one_numba_thread_steps_as_many_do(seed):
    """One numba thread takes the serial step entry (``_kernels.step_serial``), more take the
    parallel one (``step_batch``): the same numbers, unstable verdicts included."""
    import numba

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has one thread here: no parallel entry to compare with")
    rng = np.random.default_rng(seed)
    body = random_body(seed)
    worlds = [vs.worlds.TASK_WORLDS[task](body) for task in TASKS] * 2
    worlds += [vs.worlds.TASK_WORLDS["Walker-v0"](random_body(seed + 1))] * 4  # a lane group
    sims = {threads: vs.Simulator(worlds) for threads in (1, 2)}
    assert sims[1]._topo.g_lanes.any()
    threads_before = numba.get_num_threads()
    try:
        for acts in rng.uniform(0.4, 1.8, (30, len(worlds), sims[1].max_actuators)):
            active = rng.random(len(worlds)) < 0.8
            verdicts = {}
            for threads, sim in sims.items():
                numba.set_num_threads(threads)
                verdicts[threads] = sim.step(acts, active=active)
                sim.reset(verdicts[threads])
            np.testing.assert_array_equal(verdicts[1], verdicts[2])
    finally:
        numba.set_num_threads(threads_before)
    for w in range(len(worlds)):
        np.testing.assert_array_equal(sims[1].positions(w), sims[2].positions(w))
        np.testing.assert_array_equal(sims[1].velocities(w), sims[2].velocities(w))


def _world_set(body):
    """The four task worlds plus one whose terrain is loaded after the robot (the broad
    phase's dynamic-before-static order)."""
    worlds = [vs.worlds.TASK_WORLDS[t](body) for t in TASKS]
    worlds.append([vs.WorldObject("robot", body, 3, 1), vs.worlds.flat_ground()])
    return worlds


@settings(max_examples=4)
@given(seed=seeds, buffer=st.integers(1, 7))
def test_buffer_size_and_pair_list_capacity_never_change_a_result(seed, buffer):
    """The broad phase stops when the narrow-phase buffer is full and resumes where it
    stopped, and falls back to brute force when the pair list overflows: a one-pair buffer
    and a zero-capacity list must give bit-identical trajectories."""
    worlds = _world_set(random_body(seed))
    normal, small = vs.Simulator(worlds), vs.Simulator(worlds)
    B = normal.n_worlds
    small._state = small._state._replace(narrow=np.zeros((B, buffer, 3), dtype=np.int64))
    brute = vs.Simulator(worlds)
    brute._topo = brute._topo._replace(w_pcap=np.zeros(B + 1, dtype=np.int64))
    acts = np.random.default_rng(seed).uniform(0.6, 1.6, (40, B, normal.max_actuators))
    for a in acts:
        verdicts = [sim.step(a) for sim in (normal, small, brute)]
        np.testing.assert_array_equal(verdicts[0], verdicts[1])
        np.testing.assert_array_equal(verdicts[0], verdicts[2])
        for sim in (normal, small, brute):
            sim.reset(verdicts[0])
    assert brute._state.overflow.all()
    for w in range(B):
        for sim in (small, brute):
            np.testing.assert_array_equal(sim.positions(w), normal.positions(w))
            np.testing.assert_array_equal(sim.velocities(w), normal.velocities(w))


def test_a_point_gone_nan_is_handled_as_the_brute_force_definition_handles_it():
    """A NaN position makes its cells' boxes overlap everything (the definition): the pair
    list and the certificates must notice it and give the brute-force loop's verdicts and
    numbers (NaN compares equal here)."""
    worlds = _world_set(random_body(5))
    normal, brute = vs.Simulator(worlds), vs.Simulator(worlds)
    B = normal.n_worlds
    brute._topo = brute._topo._replace(w_pcap=np.zeros(B + 1, dtype=np.int64))
    acts = np.random.default_rng(5).uniform(0.6, 1.6, (6, B, normal.max_actuators))
    for step, a in enumerate(acts):
        if step == 3:
            for sim in (normal, brute):
                for w in range(B):
                    p = sim.object_slice(w, "robot").start + 2
                    sim._state.pos[p] = sim._state.pos_last[p] = np.nan
        verdicts = [sim.step(a) for sim in (normal, brute)]
        np.testing.assert_array_equal(verdicts[0], verdicts[1])
        for w in range(B):
            np.testing.assert_array_equal(brute.positions(w), normal.positions(w))
            np.testing.assert_array_equal(brute.velocities(w), normal.velocities(w))
    assert any(v.all() for v in verdicts)  # the NaN worlds went unstable


def test_free_fall_matches_gravity_with_drag():
    body = random_body(3)
    sim = vs.Simulator([[vs.WorldObject("robot", body, 0, 200)]])
    y0 = sim.com(0, "robot")[1]
    c, g = K.DRAG, K.GRAVITY
    for step in range(1, 21):
        sim.step(np.ones((1, sim.max_actuators)))
        t = step * K.SUBSTEPS * K.DT
        y = y0 - (g / c) * t + (g / c**2) * (1 - np.exp(-c * t))
        v = -(g / c) * (1 - np.exp(-c * t))
        assert sim.com(0, "robot")[1] == pytest.approx(y, abs=1e-10)
        assert sim.com_velocity(0, "robot")[1] == pytest.approx(v, abs=1e-8)


@pytest.mark.parametrize("seed", range(4))
def test_body_at_rest_with_neutral_actions_stays_put(seed):
    rng = np.random.default_rng(seed)  # a full rectangle of materials: statically stable
    body = rng.integers(1, 5, size=(rng.integers(2, 6), rng.integers(2, 6)))
    body[0, 0] = K.H_ACT
    sim = vs.Simulator([vs.worlds.walker(body)])
    start = sim.com(0, "robot")
    for _ in range(100):
        sim.step(np.ones((1, sim.max_actuators)))
    # contact jitter makes EvoGym itself drift ~0.01 in 100 steps (physics §10); nothing more
    drift = sim.com(0, "robot") - start
    assert abs(drift[0]) < 0.015
    assert abs(drift[1]) < 0.005


def rigid_side_ratios(sim, name):
    model = sim.models[0]
    cells = np.arange(model.object(name).cells.start, model.object(name).cells.stop)
    sides = np.unique(model.cell_sides[cells[model.cell_material[cells] == K.RIGID]])
    a, b = model.spring_ab[sides, 0], model.spring_ab[sides, 1]
    p = sim.positions(0)
    return np.linalg.norm(p[a] - p[b], axis=1) / K.SIDE_REST


@pytest.mark.parametrize("height", [0, 1, 10])
def test_rigid_block_keeps_its_side_lengths(height):
    # Projection pass B halves a violation of the +-3 % rigid bound once per substep, so the
    # bound holds for gentle loads and is exceeded by at most the residual of one half-step
    # under impacts or strong actuation (measured: 3.8 % after a 1-unit drop, 4.1 % with a
    # randomly driven actuator inside a rigid block). EvoGym behaves the same.
    sim = vs.Simulator(
        [
            [
                vs.WorldObject("block", np.full((3, 3), K.RIGID), 1, 1 + height),
                vs.worlds.flat_ground(),
            ]
        ]
    )
    for _ in range(300):
        sim.step(np.zeros((1, 0)))
        ratio = rigid_side_ratios(sim, "block")
        slack = 1e-3 if height <= 1 else 0.02
        assert ratio.min() > K.RIGID_LO - slack
        assert ratio.max() < K.RIGID_HI + slack


def test_driven_rigid_block_stays_near_the_rigid_bound():
    body = np.full((3, 3), K.RIGID)
    body[1, 1] = K.H_ACT
    sim = vs.Simulator([vs.worlds.walker(body)])
    for act in np.random.default_rng(0).uniform(0.6, 1.6, (300, 1, 1)):
        sim.step(act)
        ratio = rigid_side_ratios(sim, "robot")
        assert ratio.min() > K.RIGID_LO - 0.02
        assert ratio.max() < K.RIGID_HI + 0.02


def test_reset_restores_the_initial_state():
    sim = vs.Simulator([vs.worlds.carrier(random_body(5)), vs.worlds.walker(random_body(6))])
    first = [sim.positions(w) for w in range(2)]
    for a in actions(1, 10, sim.max_actuators):
        sim.step(np.stack([a, a]))
    sim.reset(np.array([True, False]))
    np.testing.assert_array_equal(sim.positions(0), first[0])
    assert sim.steps.tolist() == [0, 10]
    assert not np.array_equal(sim.positions(1), first[1])


@settings(max_examples=4)
@given(seed=seeds)
def test_self_pairs_are_linked_to_their_mirror_exactly(seed):
    """The pair list links each self-contact pair (a, b) to (b, a) whenever both are listed
    (the mirror skip relies on it) and to nothing else."""
    sim = vs.Simulator(_world_set(random_body(seed)))
    acts = np.random.default_rng(seed).uniform(0.6, 1.6, (15, sim.n_worlds, sim.max_actuators))
    for a in acts:
        sim.reset(sim.step(a))
    st, topo = sim._state, sim._topo
    checked = 0
    for w in range(sim.n_worlds):
        base, seg = int(topo.w_pcap[w]), st.pair_seg[w]
        n_obj = int(topo.w_obj[w + 1] - topo.w_obj[w])
        s = 0
        for oi in range(n_obj):
            for oj in range(oi, n_obj):
                lo, hi = base + int(seg[s]), base + int(seg[s + 1])
                s += 1
                listed = {(int(p[0]), int(p[1])): i for i, p in enumerate(st.pairs[lo:hi], lo)}
                for (a, b), i in listed.items():
                    expected = listed.get((b, a), -1) if oi == oj else -1
                    assert st.pair_mirror[i] == expected
                    checked += expected >= 0
    assert checked > 0


def _quadratic_pair_list(topo, boxes, w):
    """The candidate list by its definition: every pair of surface cells of two objects (not
    both static, not both unmovable) whose boxes are within the margin, in canonical order."""
    m = PAIR_MARGIN
    pairs = []
    surf, static = topo.surf_cells, topo.cell_static
    for oi in range(topo.w_obj[w], topo.w_obj[w + 1]):
        for oj in range(oi, topo.w_obj[w + 1]):
            if topo.obj_static[oi] or topo.obj_static[oj]:
                continue
            for a in surf[topo.obj_surf[oi] : topo.obj_surf[oi + 1]]:
                for b in surf[topo.obj_surf[oj] : topo.obj_surf[oj + 1]]:
                    A, B = boxes[a], boxes[b]
                    far = A[1] + m < B[0] or B[1] + m < A[0] or A[3] + m < B[2] or B[3] + m < A[2]
                    if a != b and not (static[a] and static[b]) and not far:
                        pairs.append((int(a), int(b)))
    return pairs


@settings(max_examples=10)
@given(seed=seeds, spread=st.sampled_from([0.0, 0.02, 0.3]), nan=st.booleans())
def test_swept_list_rebuild_lists_exactly_the_pairs_of_the_definition(seed, spread, nan):
    """Rebuilds of objects with many surface cells (BridgeWalker's terrain) sweep over cells
    ordered by x; the list must be the quadratic rule's, for boxes moved and stretched at
    random (boxes up to 0.4 wide) and with a non-finite box (which falls back to the rule)."""
    sim = vs.Simulator(
        [vs.worlds.bridge_walker(random_body(seed)), vs.worlds.walker(random_body(seed))]
    )
    topo, st_ = sim._topo, sim._state
    assert (np.diff(topo.obj_surf) > SWEEP_MIN).any()
    rng = np.random.default_rng(seed)
    for _ in range(3):  # several rebuilds: the x order carries over from the last one
        boxes = st_.boxes
        boxes[:, :2] += rng.uniform(-spread, spread, (boxes.shape[0], 1))
        boxes[:, 1] += rng.uniform(0, spread / 3, boxes.shape[0])
        boxes[:, 2:] += rng.uniform(-spread, spread, (boxes.shape[0], 1))
        if nan:
            boxes[rng.integers(boxes.shape[0]), rng.integers(2)] = np.nan
        for w in range(sim.n_worlds):
            build_pairs(topo, st_, w)
            base = int(topo.w_pcap[w])
            listed = [
                tuple(int(v) for v in p) for p in st_.pairs[base : base + st_.pair_seg[w, -1]]
            ]
            assert not st_.overflow[w]
            assert listed == _quadratic_pair_list(topo, boxes, w)
