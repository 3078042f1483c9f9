"""One registration path: a task added at any time is in the table, has its env class, is
``voxelgym/<id>`` and (with ``voxelgym.evogym`` imported) EvoGym's plain id; installed
packages' tasks load through the ``voxelgym.tasks`` entry-point group on first lookup.
Each case runs in a fresh interpreter, so the suite's registry stays the 32 tasks."""

import dataclasses
import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest

import voxelgym
from voxelgym import taskspec as ts
from voxelgym._tasks import task_world

RISER = """
import dataclasses

import numpy as np
import voxelgym
from voxelgym import taskspec as ts


def rise(before, after, episode):
    return after[1] - before[1], False


RISER = ts.Task(
    id="{id}", summary="rise", description="The rise of the COM.", family="jump",
    world="Walker-v0.json", robot_at=(5, 1), observation=(ts.Velocity(), ts.Relative()),
    measures=(ts.Com(),), outcome=rise, max_episode_steps=77, evogym_class="(none)",
)
"""


def run_python(code: str, path: str | None = None) -> str:
    env = None
    if path is not None:
        import os

        env = {**os.environ, "PYTHONPATH": path}
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=300, env=env)  # fmt: skip
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_a_task_added_after_import_is_known_everywhere():
    out = run_python(
        RISER.format(id="Riser-v0")
        + """
import gymnasium as gym
import voxelgym.evogym.envs  # EvoGym's plain ids, before the task exists

cls = voxelgym.add_task(RISER)
assert voxelgym.TASKS["Riser-v0"] is RISER and voxelgym.ENV_CLASSES["Riser-v0"] is cls
for name in ("voxelgym/Riser-v0", "Riser-v0"):
    assert gym.spec(name).max_episode_steps == 77, name
    env = gym.make(name, body=np.full((3, 3), 4))
    env.reset(seed=0)
assert voxelgym.add_task(RISER) is cls  # the same definition again: a no-op
vec = voxelgym.VoxelVectorEnv([np.full((3, 3), 4)], "Riser-v0")
assert vec.episode_limits.tolist() == [77]
try:
    voxelgym.add_task(dataclasses.replace(RISER, max_episode_steps=78))
except ValueError as exc:
    print(exc)
"""
    )
    assert "registered already, with another definition" in out


def test_the_suite_registers_through_the_same_path():
    assert set(voxelgym.TASKS) == set(voxelgym.ENV_CLASSES)
    import gymnasium as gym

    for task_id, spec in voxelgym.TASKS.items():
        assert gym.spec(f"voxelgym/{task_id}").max_episode_steps == spec.max_episode_steps


def test_an_installed_packages_tasks_load_on_first_lookup(tmp_path):
    (tmp_path / "riser_tasks.py").write_text(
        RISER.format(id="Plugged-v0") + "\nvoxelgym.add_task(RISER)\n"
    )
    (tmp_path / "other_tasks.py").write_text(RISER.format(id="Given-v0"))
    info = tmp_path / "riser_tasks-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: riser-tasks\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[voxelgym.tasks]\nriser = riser_tasks\ngiven = other_tasks:RISER\n"
    )
    out = run_python("""
import voxelgym
assert "Plugged-v0" not in voxelgym.TASKS  # nothing loads before a lookup needs it
print(voxelgym.task("Plugged-v0").max_episode_steps, voxelgym.env_id("Given-v0"))
""", path=str(tmp_path))  # fmt: skip
    assert out.split() == ["77", "voxelgym/Given-v0"]


def test_the_fingerprint_follows_the_definition_not_the_function_object():
    walker = voxelgym.task("Walker-v0")
    same = ts.fingerprint(walker)
    assert ts.fingerprint(walker) == same
    exec_ns: dict = {}
    source = "def outcome(before, after, episode):\n    return {}, False\n"
    exec(source.format("after[0] - before[0]"), exec_ns)
    first = exec_ns["outcome"]
    exec(source.format("after[0] - before[0]"), exec_ns)
    again = exec_ns["outcome"]
    exec(source.format("after[1] - before[1]"), exec_ns)
    other = exec_ns["outcome"]
    import dataclasses

    a, b, c = (
        ts.fingerprint(dataclasses.replace(walker, outcome=f)) for f in (first, again, other)
    )
    assert a == b
    assert a["outcome"] != c["outcome"]
    assert {k for k in a if a[k] != c[k]} == {"outcome"}
    longer = ts.fingerprint(dataclasses.replace(walker, max_episode_steps=501))
    assert {k for k in same if same[k] != longer[k]} == {"max_episode_steps"}


def test_an_unknown_task_still_names_the_closest_ids():
    with pytest.raises(ValueError, match="did you mean Walker-v0"):
        voxelgym.task("Walkr-v0")


@pytest.mark.parametrize("robot_at", [(100, 1), (150, 1), (-1, 1), (3, -2)])
def test_a_robot_at_outside_its_world_is_refused_when_added(robot_at):
    before = dict(ts.TASKS)
    far = dataclasses.replace(ts.task("Walker-v0"), id="Far-v0", robot_at=robot_at)
    with pytest.raises(
        ValueError,
        match=rf"Far-v0: robot_at \({robot_at[0]}, {robot_at[1]}\) "
        r"is outside the world, whose cells are x = 0..99, y >= 0",
    ):
        voxelgym.add_task(far)
    assert ts.TASKS == before
    with pytest.raises(ValueError, match=r"Far-v0: robot_at .* is outside the world"):
        task_world(far, np.full((5, 5), 3))  # a task registered without add_task: at build


def test_a_task_whose_world_file_does_not_load_is_refused_when_added(tmp_path):
    bad = tmp_path / "w.json"
    bad.write_text(
        '{"grid_width": 2, "grid_height": 1, "objects": {"a": {"indices": [5], '
        '"types": [5], "neighbors": {}}}}'
    )
    spec = dataclasses.replace(ts.task("Walker-v0"), id="Bad-v0", world=str(bad))
    with pytest.raises(ValueError, match="above the declared grid_height 1"):
        voxelgym.add_task(spec)
    assert "Bad-v0" not in ts.TASKS


@pytest.mark.parametrize("task_id", sorted(ts.TASKS))
def test_the_registry_applies_the_unstable_cost_and_end_once(task_id):
    """Every task's unstable step: its own reward (the measurements unchanged, as the engine
    keeps its snapshot) minus 3, and the end; a stable step is the task's own outcome."""
    env = gym.make(voxelgym.env_id(task_id), body=np.full((3, 3), 3)).unwrapped
    env.reset(seed=0)
    runtime, now = env.runtime, env.runtime.measures()
    own, _ = env.task.outcome(now, now, runtime.episode)
    env.reset(seed=0)
    assert runtime.outcome(now, now, True) == (float(own) - ts.UNSTABLE_COST, True)
    env.reset(seed=0)
    assert runtime.outcome(now, now, False)[0] == float(own)


def test_an_outcome_of_the_older_form_is_called_without_the_flag():
    seen = []

    def older(before, after, unstable, episode):
        seen.append(unstable)
        return 0.5 - (3.0 if unstable else 0.0), bool(unstable)

    task = dataclasses.replace(ts.task("Walker-v0"), id="Older-v0", outcome=older)
    voxelgym.add_task(task)
    env = gym.make("voxelgym/Older-v0", body=np.full((3, 3), 3)).unwrapped
    env.reset(seed=0)
    now = env.runtime.measures()
    assert env.runtime.outcome(now, now, True) == (0.5 - 3.0, True)  # the cost once
    assert env.runtime.outcome(now, now, False) == (0.5, False)
    assert seen == [False, False]


@pytest.mark.parametrize("task_id", sorted(ts.TASKS))
def test_every_compiled_row_reads_real_slots_and_only_its_own_fields(task_id):
    """Each kernel row field means one thing: object fields are slots of the env's objects
    (or unused), an episode value's index is not a slot. Before, EpisodeValue put its value
    index where the kernel read an object slot (an out-of-bounds read on
    BidirectionalWalker-v0, its value unused)."""
    task = ts.task(task_id)
    env = gym.make(voxelgym.env_id(task_id), body=np.full((3, 3), 3)).unwrapped
    programs = env.programs
    n_slots = len(task.named_objects()) + sum(len(p.contiguous()) for p in task.observation)
    ranges = programs.ranges[0, :n_slots]
    assert (ranges[:, 1] > ranges[:, 0]).all()  # every slot is an object with points
    assert programs.op_count[0] == len(task.observation)
    columns = dict(zip(ts.OP_FIELDS, programs.ops[0, : programs.op_count[0]].T, strict=True))
    for o, piece in enumerate(task.observation):
        row = {name: int(col[o]) for name, col in columns.items()}
        assert row["code"] == piece.code
        if isinstance(piece, ts.EpisodeValue):
            assert row["obj"] == row["other"] == ts.UNUSED
        else:
            assert 0 <= row["obj"] < n_slots
        if isinstance(piece, ts.EpisodeValue | ts.GoalOffset):
            assert 0 <= row["value"] < programs.values.shape[1]
        else:
            assert row["value"] == ts.UNUSED
        if isinstance(piece, ts.Offset):
            assert 0 <= row["other"] < n_slots
        elif isinstance(piece, ts.FloorSight | ts.CeilingSight):
            assert row["other"] + row["count"] <= n_slots
            assert row["count"] == len(piece.terrain)
        elif not isinstance(piece, ts.EpisodeValue):
            assert row["other"] == ts.UNUSED
    for m, (code, slot) in zip(task.measures, programs.mops[0], strict=False):
        assert code == m.code
        assert 0 <= slot < n_slots


def test_outcomes_read_measurements_by_name_and_each_is_measured_once():
    """``after["package.x"]`` is the label of the task's own declaration (the suite reads no
    hand-kept index); positions still work (a user's ``after[1]``); a name the task does not
    measure, or a value measured twice, is one clear error."""
    task = ts.task("Carrier-v0")
    assert task.measure_labels() == ("robot.x", "robot.y", "package.x", "package.y")
    env = gym.make("voxelgym/Carrier-v0", body=np.full((3, 3), 3)).unwrapped
    env.reset(seed=0)
    now = env.runtime.measures()
    assert now["package.y"] == now[3] == env.runtime.com("package")[1]
    with pytest.raises(KeyError, match=r"no measurement 'box\.x'; this task measures robot\.x"):
        _ = now["box.x"]
    twice = dataclasses.replace(task, id="Twice-v0", measures=(ts.Com(), ts.Com()))
    with pytest.raises(ValueError, match=r"measures robot\.x, robot\.y twice"):
        voxelgym.add_task(twice)
    assert "Twice-v0" not in ts.TASKS
