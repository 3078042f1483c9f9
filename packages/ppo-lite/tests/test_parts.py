"""GAE, running statistics and the PPO losses against plain computations."""

import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import ppo_lite as pl
from ppo_lite.trainer import ppo_losses

floats = st.floats(-10, 10, allow_nan=False, width=32)


@given(
    r=arrays(np.float32, (7, 3), elements=floats),
    v=arrays(np.float32, (7, 3), elements=floats),
    d=arrays(np.bool_, (7, 3)),
    nv=arrays(np.float32, (3,), elements=floats),
)
def test_gae_matches_a_plain_loop(r, v, d, nv):
    gamma, lam = 0.99, 0.95
    adv, ret = pl.gae(
        torch.tensor(r), torch.tensor(v), torch.tensor(d), torch.tensor(nv), gamma, lam
    )
    expect = np.zeros_like(r, dtype=np.float64)
    for e in range(3):
        g = 0.0
        for t in reversed(range(7)):
            nxt = nv[e] if t == 6 else v[t + 1, e]
            m = 0.0 if d[t, e] else 1.0
            delta = r[t, e] + gamma * nxt * m - v[t, e]
            g = delta + gamma * lam * m * g
            expect[t, e] = g
    np.testing.assert_allclose(adv.numpy(), expect, rtol=1e-4, atol=1e-3)
    np.testing.assert_allclose(ret.numpy(), expect + v, rtol=1e-4, atol=1e-3)


@given(
    batches=st.lists(
        arrays(
            np.float64, st.tuples(st.integers(1, 6), st.just(2)), elements=st.floats(-1e3, 1e3)
        ),
        min_size=1,
        max_size=6,
    )
)
def test_running_statistics_match_numpy(batches):
    rms = pl.RunningMeanStd((2,))
    for b in batches:
        rms.update(b)
    data = np.concatenate(batches)
    n = data.shape[0]
    # SB3 starts from mean 0, var 1 with weight 1e-4: the pooled result of that prior and data
    w = 1e-4
    mean = (data.sum(0)) / (n + w)
    var = (w * 1.0 + w * mean**2 + ((data - mean) ** 2).sum(0)) / (n + w)
    np.testing.assert_allclose(rms.mean, mean, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(rms.var, var, rtol=1e-7, atol=1e-7)
    assert rms.count == pytest.approx(n + w)


def test_losses_by_hand():
    logp = torch.tensor([[np.log(1.5), np.log(0.5)]])
    old = torch.zeros((1, 2))
    adv = torch.tensor([[1.0, 2.0]])
    # ratios 1.5 and 0.5, clip 0.1: min(1.5, 1.1) * 1 = 1.1 and min(0.5, 0.9) * 2 = 1.0
    value = torch.tensor([[2.0, 0.0]])
    old_v = torch.tensor([[1.0, 0.0]])
    ret = torch.tensor([[1.5, 1.0]])
    # V 2.0 (clipped 1.1): max((0.5)^2, (-0.4)^2) = 0.25; V 0 (clipped 0): 1.0 -> 0.5 * 0.625
    ent = torch.tensor([[0.3, 0.5]])
    a, v, e = ppo_losses(logp, old, adv, value, old_v, ret, ent, 0.1)
    assert a.item() == pytest.approx(-(1.1 + 1.0) / 2, rel=1e-6)
    assert v.item() == pytest.approx(0.5 * (0.25 + 1.0) / 2, rel=1e-6)
    assert e.item() == pytest.approx(0.4, rel=1e-6)


def test_config_is_frozen_and_checked():
    c = pl.PPOConfig()
    assert (c.num_envs, c.num_steps, c.epochs, c.minibatches, c.clip) == (4, 128, 4, 4, 0.1)
    with pytest.raises(AttributeError):
        c.lr = 1.0
    with pytest.raises(ValueError, match="divisible"):
        pl.PPOConfig(minibatches=3)


@given(
    dims=st.lists(st.integers(1, 4), min_size=1, max_size=4),
    steps=st.integers(1, 5),
    seed=st.integers(0, 2**16),
    scale=st.floats(1e-3, 1e3),
)
def test_batched_running_statistics_equal_each_member_alone_bit_for_bit(dims, steps, seed, scale):
    """The population trainer's one-call merge gives every member exactly its own statistics."""
    rng = np.random.default_rng(seed)
    K, D, n = len(dims), max(dims), 4
    batch = pl.RunningMeanStdBatch(K, (D,), dims=dims)
    alone = [pl.RunningMeanStd((d,)) for d in dims]
    returns = pl.RunningMeanStdBatch(K)
    returns_alone = [pl.RunningMeanStd(()) for _ in dims]
    for _ in range(steps):
        x = rng.normal(size=(K, n, D)) * scale
        r = rng.normal(size=(K, n)) * scale
        batch.update(x)
        returns.update(r)
        for k, d in enumerate(dims):
            alone[k].update(x[k, :, :d])
            returns_alone[k].update(r[k])
    for k in range(K):
        for mine, own in ((batch[k], alone[k]), (returns[k], returns_alone[k])):
            np.testing.assert_array_equal(mine.mean, own.mean)
            np.testing.assert_array_equal(mine.var, own.var)
            assert mine.count == own.count
            assert mine.state_dict()["mean"].shape == own.state_dict()["mean"].shape


def test_batched_running_statistics_load_a_member_and_refuse_a_wrong_shape():
    batch = pl.RunningMeanStdBatch(2, (3,), dims=[2, 3])
    batch[0].load_state_dict({"mean": [1.0, 2.0], "var": [3.0, 4.0], "count": 5.0})
    assert batch[0].mean.tolist() == [1.0, 2.0]
    assert batch[0].count == 5.0
    assert batch[1].mean.tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="shape"):
        batch[1].load_state_dict({"mean": [1.0, 2.0], "var": [3.0, 4.0], "count": 5.0})
