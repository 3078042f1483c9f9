"""Trainer behaviour: learning on a toy task, exact resumption, batched == alone, checkpoints."""

import numpy as np
import pytest
import torch
from hypothesis import example, given, settings
from hypothesis import strategies as st

import ppo_lite as pl
from ppo_lite.policy import actor_critic

CFG = pl.PPOConfig(eval_interval=2, num_steps=32, action_shift=False)


def trainer(dims=((3, 1),), seed=0, cfg=CFG, pad_to=None):
    env = pl.PointMassVectorEnv(
        [d for d in dims for _ in range(cfg.num_envs)], horizon=20, pad_to=pad_to
    )
    ev = pl.PointMassVectorEnv(list(dims), horizon=20, pad_to=pad_to)
    return pl.PopulationTrainer(
        env,
        ev,
        len(dims),
        cfg,
        seeds=[seed + k for k in range(len(dims))],
        keys=[str(d) for d in dims],
    )


@pytest.fixture(autouse=True)
def _single_thread():
    torch.set_num_threads(1)


def params(t):
    return {n: p.detach().clone() for n, p in t.params.items()}


def test_learns_the_point_mass_task():
    cfg = pl.PPOConfig(eval_interval=10, action_shift=False)
    env, ev = pl.PointMassVectorEnv([(3, 1)] * 4), pl.PointMassVectorEnv([(3, 1)])
    t = pl.Trainer(env, ev, cfg, seed=0)
    t.train(121)
    first, last = t.curve[0][1], t.fitness()
    # standing still scores -100 over the 50 steps; PPO gets within ~-50 in 120 iterations
    assert first < -80
    assert last > -60
    assert [i for i, _ in t.curve] == list(range(0, 121, 10))


def test_resume_equals_one_uninterrupted_run_bit_for_bit():
    a, b = trainer(), trainer()
    a.train(6)
    b.train(2)
    b.train(1)
    b.train(3)
    for n, p in params(a).items():
        assert torch.equal(p, params(b)[n]), n
    assert a.curves == b.curves
    np.testing.assert_array_equal(a.obs_rms[0].mean, b.obs_rms[0].mean)


def test_population_equals_each_controller_alone():
    dims = [(3, 1), (2, 2), (3, 3)]
    together = trainer(dims, seed=10)
    together.train(4)
    for k, d in enumerate(dims):
        alone = trainer([d], seed=10 + k)
        alone.train(4)
        for n, p in params(alone).items():
            q = params(together)[n][k : k + 1]
            sl = tuple(slice(0, s) for s in p.shape)
            torch.testing.assert_close(q[sl], p, rtol=1e-5, atol=1e-6)
        assert [i for i, _ in alone.curves[0]] == [i for i, _ in together.curves[k]]
        np.testing.assert_allclose(
            [r for _, r in alone.curves[0]], [r for _, r in together.curves[k]], rtol=1e-5
        )


def test_same_padding_makes_batched_equal_alone_bit_for_bit():
    """With one padded shape, nothing a controller computes depends on its batch-mates."""
    dims = [(3, 1), (2, 2), (3, 3)]
    together = trainer(dims, seed=10, pad_to=(3, 3))
    together.train(4)
    for k, d in enumerate(dims):
        alone = trainer([d], seed=10 + k, pad_to=(3, 3))
        alone.train(4)
        for n, p in params(alone).items():
            assert torch.equal(params(together)[n][k : k + 1], p), n
        assert alone.curves[0] == together.curves[k]
        assert alone.stats[0] == together.stats[k]  # diagnostics too, to the bit


@settings(max_examples=25)
@given(
    K=st.integers(1, 30),
    pad=st.sampled_from([(3, 3), (52, 25), (106, 25), (110, 25)]),
    seed=st.integers(0, 2**16),
)
@example(K=3, pad=(106, 25), seed=0)  # found on Walker bodies: bmm's one-row path depends on K
def test_deterministic_actions_of_a_member_never_depend_on_its_batch(K, pad, seed):
    """Evaluation acts on one observation per controller, a shape where torch's bmm rounds
    differently for different K: the actions must still be each member's own."""
    rng = np.random.default_rng(seed)
    dims = [(int(rng.integers(1, 4)), int(rng.integers(1, 4))) for _ in range(K)]
    together = trainer(dims, seed=seed, pad_to=pad)
    obs = rng.normal(size=(K, pad[0])) * 3
    acts = together.act(obs)
    for k in {0, K - 1, K // 2}:
        alone = trainer([dims[k]], seed=seed + k, pad_to=pad)
        assert np.array_equal(alone.act(obs[k : k + 1])[0], acts[k]), k
    with torch.no_grad():
        batched = actor_critic(together.params, together._normalize(obs))[0][:, 0, :]
    mask = together.act_mask.numpy()
    np.testing.assert_allclose(
        acts, np.where(mask, batched.double().numpy(), 0.0), rtol=2e-6, atol=1e-6
    )


def test_checkpoint_round_trip_and_errors(tmp_path):
    a = trainer()
    a.train(3)
    a.save(tmp_path / "a.pt")
    b = trainer(seed=5)
    b.load(tmp_path / "a.pt")
    for n, p in params(a).items():
        assert torch.equal(p, params(b)[n])
    assert b.iteration.tolist() == [3]
    assert b.curves == a.curves
    c = trainer(dims=((2, 1),))
    with pytest.raises(ValueError, match="controllers"):
        c.load(tmp_path / "a.pt")
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="not a readable ppo-lite checkpoint"):
        a.load(tmp_path / "bad.pt")
    with pytest.raises(ValueError, match="not a ppo-lite checkpoint"):
        a.load_state_dict({"format": "other"})


def _same_member(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for name in a:
        tensors = isinstance(a[name], dict) and all(
            isinstance(v, torch.Tensor) for v in a[name].values()
        )
        if tensors:
            assert all(torch.equal(a[name][n], b[name][n]) for n in a[name]), name
        else:
            assert repr(a[name]) == repr(b[name]), name


def test_a_checkpoint_of_the_first_format_still_loads():
    """tests/data/population-ppo-lite-1.pt: the population below after 3 iterations, saved
    by ppo-lite 0.1.0 in its first format (one padded tensor per parameter)."""
    from pathlib import Path

    dims = ((3, 1), (2, 2))
    loaded = trainer(dims, seed=11)
    loaded.load(Path(__file__).parent / "data" / "population-ppo-lite-1.pt")
    again = trainer(dims, seed=7)  # the population that wrote the file
    again.train(3)
    again.restart()  # as loading does: fresh episodes (the restart rule)
    for k in range(2):
        _same_member(loaded.member_state(k), again.member_state(k))
    loaded.train(2)
    again.train(2)
    assert loaded.curves == again.curves
    with pytest.raises(ValueError, match="written by a newer ppo-lite"):
        loaded.load_state_dict({"format": "ppo-lite/9"})


def test_env_size_mismatch_is_reported():
    env, ev = pl.PointMassVectorEnv([(3, 1)] * 3), pl.PointMassVectorEnv([(3, 1)])
    with pytest.raises(ValueError, match="need 4"):
        pl.Trainer(env, ev, CFG)


def test_members_move_between_populations():
    """A member taken out of one population and put into another (next to a new member)
    continues as it would alone after a restart: offspring in, dead members out."""
    dims = [(3, 1), (2, 2)]
    first = trainer(dims, seed=20)
    first.train(3)
    survivor = first.member_state(1)
    # next generation: the survivor (2, 2) and a new member (3, 3), at different iterations
    nxt = trainer([(2, 2), (3, 3)], seed=40)
    nxt.load_member(0, survivor)
    assert nxt.iteration.tolist() == [3, 0]
    # reference: the same member alone, saved after 3 iterations and restarted
    alone = trainer([(2, 2)], seed=21)
    alone.train(3)
    restarted = trainer([(2, 2)], seed=99)
    restarted.load_member(0, alone.member_state(0))
    for n, p in params(restarted).items():
        q = params(nxt)[n][0:1]
        sl = tuple(slice(0, s) for s in p.shape)
        torch.testing.assert_close(q[sl], p, rtol=1e-5, atol=1e-6)
    nxt.restart()
    restarted.restart()
    nxt.train(2)
    restarted.train(2)
    for n, p in params(restarted).items():
        q = params(nxt)[n][0:1]
        sl = tuple(slice(0, s) for s in p.shape)
        torch.testing.assert_close(q[sl], p, rtol=1e-5, atol=1e-6)
    assert nxt.iteration.tolist() == [5, 2]
    assert [i for i, _ in nxt.curves[0]] == [i for i, _ in restarted.curves[0]]
    np.testing.assert_allclose(
        [r for _, r in nxt.curves[0]], [r for _, r in restarted.curves[0]], rtol=1e-5
    )
    with pytest.raises(ValueError, match="slot 1"):
        nxt.load_member(1, survivor)


def test_training_diagnostics_are_recorded_per_iteration_and_member():
    """One row per controller and iteration with every diagnostic; their ranges hold; the
    first iteration's entropy is the initial policy's (std 1: 0.5 log(2 pi e) per action
    dimension); a member's rows are those it has alone (the batch changes nothing)."""
    dims = ((3, 1), (4, 2))
    t = trainer(dims)
    t.train(5)
    for k, (_, actions) in enumerate(dims):
        rows = t.stats[k]
        assert [r["iteration"] for r in rows] == list(range(5))
        assert all(set(r) == {"iteration", *pl.STAT_NAMES} for r in rows)
        for r in rows:
            assert r["approx_kl"] >= 0
            assert 0 <= r["clip_fraction"] <= 1
            assert r["value_loss"] >= 0
            assert r["explained_variance"] <= 1
        assert rows[0]["entropy"] == pytest.approx(
            actions * 0.5 * np.log(2 * np.pi * np.e), rel=1e-2
        )
    alone = trainer((dims[1],), seed=1)
    alone.train(5)
    for mine, theirs in zip(t.stats[1], alone.stats[0], strict=True):
        assert mine == pytest.approx(theirs, rel=1e-5, abs=1e-7)


def test_sb3_switches_default_to_v1_and_each_changes_training():
    """The defaults are v1's (a checkpoint written before the switches existed loads); each
    SB3 setting is deterministic and changes what is learned."""
    base = trainer()
    base.train(3)
    state = base.member_state(0)
    for name in ("advantage_norm", "time_limit_bootstrap", "actor_head_gain",
                 "critic_head_gain", "value_loss"):  # fmt: skip
        del state["config"][name]
    fresh = trainer()
    fresh.load_member(0, state)
    import dataclasses

    variants = {
        "advantage_norm": "minibatch",
        "time_limit_bootstrap": True,
        "actor_head_gain": 0.01,
        "critic_head_gain": 1.0,
        "value_loss": "sb3",
    }
    for name, value in variants.items():
        cfg = dataclasses.replace(CFG, **{name: value})
        a, b = trainer(cfg=cfg), trainer(cfg=cfg)
        a.train(3)
        b.train(3)
        assert all(torch.equal(p, params(b)[n]) for n, p in params(a).items()), name
        assert any(not torch.equal(p, params(base)[n]) for n, p in params(a).items()), name
        assert all(torch.isfinite(p).all() for p in a.params.values()), name


def test_head_gains_scale_the_initial_heads():
    import dataclasses

    t = trainer(cfg=dataclasses.replace(CFG, actor_head_gain=0.01, critic_head_gain=1.0))
    am, co = t.params["am"][0].detach(), t.params["co"][0].detach()  # (in, out) layouts
    torch.testing.assert_close(am.T @ am, 0.01**2 * torch.eye(am.shape[1]), atol=1e-6, rtol=0)
    assert float((co**2).sum()) == pytest.approx(1.0, rel=1e-5)


def test_the_sb3_value_loss_is_the_clipped_squared_error():
    torch.manual_seed(0)
    v, v_old, ret = torch.randn(2, 8), torch.randn(2, 8), torch.randn(2, 8)
    zeros = torch.zeros(2, 8)
    _, loss, _ = pl.trainer.ppo_losses(zeros, zeros, zeros, v, v_old, ret, zeros, 0.1, "sb3")
    v_clip = v_old + (v - v_old).clamp(-0.1, 0.1)
    torch.testing.assert_close(loss, ((v_clip - ret) ** 2).mean(dim=1))
    _, loss_v1, _ = pl.trainer.ppo_losses(zeros, zeros, zeros, v, v_old, ret, zeros, 0.1)
    torch.testing.assert_close(
        loss_v1, 0.5 * torch.max((v - ret) ** 2, (v_clip - ret) ** 2).mean(dim=1)
    )
