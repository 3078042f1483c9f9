"""MorphVAE: seeded, valid and new proposals, the original's schedules, a loss that learns,
and a refit that moves the design distribution towards fitness."""

import math
import subprocess
import sys

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import morph_evolve as me
import morph_vae as mv


def rigid(members) -> list[float]:
    """A synthetic fitness: the number of rigid voxels."""
    return [float((m.body == 1).sum()) for m in members]


def run(config: mv.MorphVAEConfig, seed: int) -> mv.MorphVAESearch:
    search = mv.MorphVAESearch(config, seed=seed)
    while not search.done:
        search.tell(rigid(search.ask()))
    return search


SMALL = mv.MorphVAEConfig(population_size=6, max_evaluations=18, steps_first=5, steps_last=15)


def test_a_seed_gives_the_same_run_and_another_seed_another():
    a, b, c = run(SMALL, 3), run(SMALL, 3), run(SMALL, 4)
    bodies = [m.body.tolist() for m in a.history.values()]
    assert bodies == [m.body.tolist() for m in b.history.values()]
    assert bodies != [m.body.tolist() for m in c.history.values()]
    assert a.losses == b.losses
    assert a.survivor_history == b.survivor_history


def test_results_do_not_depend_on_torchs_thread_count():
    threads = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        one = run(SMALL, 5)
        torch.set_num_threads(2)
        two = run(SMALL, 5)
    finally:
        torch.set_num_threads(threads)
    assert [m.hash for m in one.history.values()] == [m.hash for m in two.history.values()]
    assert one.losses == two.losses


@settings(max_examples=8)
@given(
    seed=st.integers(0, 2**20),
    population=st.integers(2, 7),
    generations=st.integers(1, 4),
    explore=st.sampled_from([0.0, 0.5, 1.0]),
)
def test_every_proposal_is_a_valid_body_never_evaluated_before(
    seed, population, generations, explore
):
    config = mv.MorphVAEConfig(
        population_size=population,
        max_evaluations=population * generations - (generations > 1),  # a short last one
        explore_rate=explore,
        tau=0.7,
        steps_first=2,
        steps_last=4,
        max_draws=40,
    )
    search = run(config, seed)
    hashes = [m.hash for m in search.history.values()]
    assert len(hashes) == len(set(hashes)) == config.max_evaluations
    assert all(me.is_valid_body(m.body) and m.parent_id is None for m in search.history.values())
    for p in search.proposals:
        n = p.from_vae + p.from_sampler
        assert p.draws < config.max_draws + population
        if explore and p.generation > 0:
            quota = mv.exploration_quota(n, explore, p.generation, config.generations)
            assert p.explorations == min(quota, n)
            assert p.explorations + p.exploitations <= n
        else:
            assert p.explorations == 0


def test_the_original_schedules():
    assert [mv.refit_steps(g, 40) for g in (0, 39)] == [50, 250]
    steps = [mv.refit_steps(g, 40) for g in range(40)]
    assert steps == sorted(steps)
    assert mv.refit_steps(0, 1) == 50
    assert mv.exploration_quota(25, 0.5, 0, 40) == 0
    assert mv.exploration_quota(25, 0.5, 1, 40) == math.ceil(25 * 0.5 * 38 / 39)
    assert mv.exploration_quota(25, 0.5, 39, 40) == 0
    w = mv.refit_weights(np.array([1.0, 2.0, -np.inf]), tau=1.5)
    np.testing.assert_allclose(w[:2], np.exp([0.0, 1.5]) / np.exp([0.0, 1.5]).sum())
    assert w[2] == 0.0
    np.testing.assert_allclose(mv.refit_weights(np.array([-np.inf] * 4), 1.5), 0.25)
    huge = mv.refit_weights(np.array([1e6, 1e6 + 1]), tau=1.5)  # no overflow
    assert np.isfinite(huge).all()
    assert huge.sum() == pytest.approx(1.0)


def test_the_reconstruction_loss_falls_on_a_fixed_set():
    rng = np.random.default_rng(0)
    bodies = torch.as_tensor(np.array([me.sample_body((5, 5), rng).ravel() for _ in range(20)]))
    data = mv.one_hot(bodies)
    torch.manual_seed(0)
    model = mv.BodyVAE()
    gen = torch.Generator().manual_seed(0)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    reconstruction = []
    for _ in range(1000):
        nll, kl = model.elbo_terms(data, gen)
        loss = (nll + kl).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        reconstruction.append(float(nll.detach().mean()))
    assert np.isfinite(reconstruction).all()
    # A decoder that ignored h could reach at best the per-cell entropy of the set (36.6
    # nats here); far below it, the latent code carries the bodies themselves.
    counts = [np.bincount(bodies[:, c].numpy(), minlength=5) / 20 for c in range(25)]
    marginal = -sum((p[p > 0] * np.log(p[p > 0])).sum() for p in counts)
    assert np.mean(reconstruction[:10]) > marginal
    assert np.mean(reconstruction[-50:]) < 0.5 * marginal


@settings(max_examples=3)
@given(seed=st.integers(0, 2**20))
def test_the_fitness_weighted_refit_moves_the_designs_towards_fitness(seed):
    config = mv.MorphVAEConfig(population_size=10, max_evaluations=80, steps_first=40,
                               steps_last=80)  # fmt: skip
    search = mv.MorphVAESearch(config, seed=seed)
    before = (search.sample(400) == 1).sum(axis=(1, 2)).mean()
    first = np.mean(rigid(search.members))
    while not search.done:
        search.tell(rigid(search.ask()))
    after = (search.sample(400) == 1).sum(axis=(1, 2)).mean()
    last = np.mean(rigid(search.members))
    assert after > before + 3  # the model's own draws hold more rigid voxels
    assert last > first + 3  # and so do the proposals


def test_call_order_and_lengths_are_checked():
    search = mv.MorphVAESearch(SMALL, seed=0)
    with pytest.raises(RuntimeError, match="commit\\(\\) before ask"):
        search.commit([0], [0.0] * 6)
    search.ask()
    with pytest.raises(RuntimeError, match="ask\\(\\) called twice"):
        search.ask()
    with pytest.raises(ValueError, match="must have 6 entries"):
        search.select([1.0, 2.0])
    with pytest.raises(ValueError, match="NaN"):
        search.tell([math.nan] * 6)
    survivors = search.select([float(i) for i in range(6)])
    k = me.survivor_count(6, 18, 6, 0.6, 2)  # the GA's schedule: 3 of 6 here
    assert list(survivors) == list(range(6 - k, 6))
    with pytest.raises(ValueError, match="must be >= population_size"):
        mv.MorphVAEConfig(population_size=5, max_evaluations=3)


def test_imports_without_the_simulator():
    code = (
        "import sys, morph_vae; "
        "bad = {'voxelsim', 'voxelgym', 'ppo_lite', 'numba'} & set(sys.modules); "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
