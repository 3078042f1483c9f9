"""The numba kernels equal the naive reference stepper (tests/reference.py)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import ReferenceWorld
from strategies import KINDS, actions, random_body, seeds, shapes, small_world

import voxelsim as vs


def compare(objects, acts):
    model = vs.build_world(objects)
    ref, sim = ReferenceWorld(model), vs.Simulator([model])
    for a in acts:
        u_ref = ref.step(a)
        u_sim = sim.step(a[None])[0]
        assert u_ref == u_sim
        if u_ref:
            break
        np.testing.assert_allclose(sim.positions(0), ref.snap_x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(sim.velocities(0), ref.snap_v, rtol=0, atol=1e-6)
    return ref, sim


@settings(max_examples=15)
@given(kind=st.sampled_from(KINDS), shape=shapes, body_seed=seeds, act_seed=seeds)
def test_kernels_equal_the_reference_on_random_bodies(kind, shape, body_seed, act_seed):
    body = random_body(body_seed, shape)
    model = vs.build_world(small_world(kind, body))
    compare(small_world(kind, body), actions(act_seed, 20, model.n_actuators))


@pytest.mark.parametrize("task", sorted(vs.worlds.TASK_WORLDS))
def test_kernels_equal_the_reference_in_the_task_worlds(task):
    body = np.array(
        [[1, 1, 2, 2, 1], [4, 3, 3, 4, 2], [3, 0, 1, 0, 3], [4, 0, 2, 0, 4], [3, 0, 0, 0, 3]]
    )
    objects = vs.worlds.TASK_WORLDS[task](body)
    n = vs.build_world(objects).n_actuators
    t = np.arange(6)[:, None]
    ref, sim = compare(objects, 1 + 0.5 * np.sin(0.2 * t + np.arange(n)))
    np.testing.assert_array_equal(sim.positions(0), ref.snap_x)  # bit for bit
