"""Facts that two packages must state alike because neither may import the other."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import morph_evolve as me
import voxelsim as vs
from voxelsim._build import is_connected as sim_is_connected

GRIDS = st.tuples(st.integers(1, 6), st.integers(1, 6)).flatmap(
    lambda shape: arrays(np.int64, shape, elements=st.integers(0, 4))
)


@settings(max_examples=300, deadline=None)
@given(GRIDS)
def test_connectivity_agrees_between_the_ga_and_the_simulator(grid):
    """morph-evolve's body check (physics §8.1) and voxelsim's object check under full
    connectivity (physics §2.1) accept exactly the same grids."""
    assert me.is_connected(grid) == sim_is_connected(grid)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 10**6))
def test_every_sampled_body_builds_as_a_world(seed):
    """A body the GA samples or mutates is one the simulator accepts."""
    rng = np.random.default_rng(seed)
    body = me.sample_body((5, 5), rng)
    child = me.mutate(body, rng)
    for grid in (body, child):
        if grid is not None:
            vs.build_world(vs.worlds.walker(grid))


def test_every_registered_task_is_a_codesign_task_with_laser_words():
    """codesign and LASeR read voxelgym's registry: each task validates as a run setting and
    has a prompt sentence (LASeR's own for its four, the task's definition otherwise)."""
    import morph_laser as ml
    import voxelgym
    from codesign.config import RunConfig
    from codesign.searches import laser_task_text

    for task_id in voxelgym.TASKS:
        RunConfig.from_mapping({"task": task_id}).validate()
        ml.LaserConfig(task_id, task_text=laser_task_text(task_id))
    assert set(ml.prompts.TASKS) <= set(voxelgym.TASKS)


def test_the_ga_and_the_engine_agree_on_the_material_codes():
    """morph-evolve keeps its own five codes so that the GA imports without the simulator
    (morph-vae's tests assert it); voxelsim's constants are the definition they must equal."""
    import morph_evolve.bodies as bodies
    from voxelsim import constants

    for name in ("EMPTY", "RIGID", "SOFT", "H_ACT", "V_ACT"):
        assert getattr(bodies, name) == getattr(constants, name), name


def test_a_speed_ratio_restated_in_a_readme_is_one_of_the_current_figures():
    """docs/benchmarks.md's Current figures is the one home of every speed figure: a ratio
    (``33x``, ``12.4x-68.1x``) a README restates must be one that table gives."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    text = (root / "docs" / "benchmarks.md").read_text()
    table = text.split("## Current figures", 1)[1].split("\n## ", 1)[0]
    ratio = re.compile(r"(?<![\w.])(\d+(?:\.\d+)?)(?:x?-(\d+(?:\.\d+)?))?x\b")
    known = {n for match in ratio.finditer(table) for n in match.groups() if n}
    readmes = [root / "README.md", *sorted((root / "packages").glob("*/README.md"))]
    quoted = 0
    for readme in readmes:
        for match in ratio.finditer(readme.read_text()):
            for number in filter(None, match.groups()):
                quoted += 1
                assert number in known, (
                    f"{readme.relative_to(root)} says {match.group(0)}: {number}x is not in "
                    "docs/benchmarks.md's Current figures"
                )
    assert quoted >= 3  # the root's and voxelgym's headline ratios are checked
