"""A user's own task in every process: a task module given by path or by name, or an
installed package's entry point, trains on two workers, reopens from any folder, resumes
after kill -9 to the uninterrupted run's exports and runs as a study cell; a changed
definition and bad modules are refused in one line, writing nothing. Every command runs in a
process of its own (this one never imports the modules: the registry of the tests that share
it stays voxelgym's)."""

import re
from pathlib import Path

import pytest
from helpers import TINY, codesign, exports_from, kill_when

MODULE = '''
import voxelgym
from voxelgym import taskspec as ts


def rise(before, after, episode):
    """The rise of the robot's centre of mass (an unstable step: the registry's -3 and end)."""
    return after[1] - before[1], False


RISER = ts.Task(
    id="{task_id}", summary="rise as high as possible", description="The COM's rise.",
    family="jump", world="Walker-v0.json", robot_at=(1, 1),
    observation=(ts.Velocity(), ts.Relative()), measures=(ts.Com(),), outcome=rise,
    max_episode_steps=40, evogym_class="(none: a custom task)",
)
{register}
'''
RUN = ["--task", "Riser-v0", *TINY, "--workers", "2", "--quiet"]


def module_text(task_id="Riser-v0", register="voxelgym.add_task(RISER)"):
    return MODULE.format(task_id=task_id, register=register)


@pytest.fixture(scope="module")
def place(tmp_path_factory):
    """A module folder, the folder runs start in, another folder, and a run of the task
    module given by a path relative to where it starts, on two workers."""
    root = tmp_path_factory.mktemp("own")
    (root / "mods").mkdir()
    (root / "mods" / "my_tasks.py").write_text(module_text())
    for name in ("start", "elsewhere"):
        (root / name).mkdir()
    codesign(
        "run", "--task-module", "../mods/my_tasks.py", *RUN, "--out", "run", cwd=root / "start"
    )
    return root


def test_a_run_of_a_task_module_reopens_from_any_folder(place):
    run = place / "start" / "run"
    elsewhere = place / "elsewhere"
    shown = codesign("show", str(run), cwd=elsewhere).stdout
    assert "Riser-v0" in shown
    assert "finished" in shown
    exported = exports_from(run, elsewhere)
    assert exported["bodies"].count("\n") == 1 + 5
    assert exported == exports_from(run, place / "start")
    out = codesign("render", str(run), "--best", "--out", "robot.gif", cwd=elsewhere).stdout
    steps = int(re.search(r"over (\d+) steps", out).group(1))
    assert 1 <= steps <= 40  # the module's episode length
    assert (elsewhere / "robot.gif").is_file()


def test_kill_9_and_resume_from_another_folder_equals_the_uninterrupted_run(place):
    start, elsewhere = place / "start", place / "elsewhere"
    args = ["run", "--task-module", str(place / "mods" / "my_tasks.py"), *RUN[:-1], "--log",
            "plain", "--out", "killed"]  # fmt: skip
    kill_when(args, "generation 0:", cwd=start, pause=0.3)
    codesign("resume", str(start / "killed"), "--workers", "2", "--quiet", cwd=elsewhere)
    assert exports_from(start / "killed", elsewhere) == exports_from(start / "run", elsewhere)


def test_a_study_cell_with_a_task_module_equals_the_run(place):
    plan = place / "mods" / "plan.toml"
    plan.write_text(
        '[base]\ntask = "Riser-v0"\ntask_module = "my_tasks.py"\nbudget = 5\npopulation = 3\n'
        "L = 4\nU = 8\nI = 2\nc_star = 12.0\neval_interval = 2\ncheckpoint_every = 4\n\n"
        '[[grid]]\nschedule = ["adacontrol"]\nseed = [0]\n'
    )
    codesign(
        "study", str(plan), "--out", "study", "--workers", "2", "--quiet", cwd=place / "start"
    )
    cell = place / "start" / "study" / "runs" / "Riser-v0-adacontrol-seed0"
    reference = exports_from(place / "start" / "run", place / "elsewhere")
    assert exports_from(cell, place / "elsewhere") == reference
    table = codesign(
        "study", "show", str(place / "start" / "study"), cwd=place / "elsewhere"
    ).stdout
    assert "1/1 runs finished" in table


def test_a_module_by_name_and_an_installed_packages_entry_point_train_the_same(place, tmp_path):
    path = {"PYTHONPATH": str(place / "mods")}
    codesign("run", "--task-module", "my_tasks", *RUN, "--out", str(tmp_path / "named"),
        cwd=place / "elsewhere", env=path)  # fmt: skip
    expected = exports_from(place / "start" / "run", place / "elsewhere")
    assert exports_from(tmp_path / "named", tmp_path, env=path) == expected
    plugin = tmp_path / "site"
    plugin.mkdir()
    (plugin / "plugged_tasks.py").write_text(module_text("Plugged-v0"))
    info = plugin / "plugged_tasks-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: plugged-tasks\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[voxelgym.tasks]\nplugged = plugged_tasks\n")
    site = {"PYTHONPATH": str(plugin)}
    codesign("run", "--task", "Plugged-v0", *RUN[2:], "--out", str(tmp_path / "plugged"),
        cwd=tmp_path, env=site)  # fmt: skip
    assert exports_from(tmp_path / "plugged", place, env=site) == expected


def test_a_changed_definition_is_refused_on_resume_and_reevaluate(tmp_path):
    module = tmp_path / "changing.py"
    module.write_text(module_text())
    codesign(
        "run", "--task-module", str(module), *RUN, "--budget", "3", "--out", "run", cwd=tmp_path
    )
    changed = module_text().replace("return after[1] - before[1], False",
                                    "return 2 * (after[1] - before[1]), False")  # fmt: skip
    assert changed != module_text()
    module.write_text(changed)
    for verb in (["resume", "run"], ["reevaluate", "run", "--iterations", "4"]):
        done = codesign(*verb, cwd=tmp_path, check=False)
        assert done.returncode == 1, done.stderr
        line = done.stderr.strip()
        assert len(line.splitlines()) == 1, line
        assert str(module) in line
        assert "changed: outcome" in line
    assert (
        "reevaluations\n" not in codesign("show", "run", cwd=tmp_path).stdout
    )  # readers still read


@pytest.mark.parametrize(
    ("given", "text", "message"),
    [
        ("no_such_module_anywhere", None, "is not importable"),
        ("missing.py", None, "no such file"),
        (
            "raising.py",
            "raise RuntimeError('broken on purpose')\n",
            "RuntimeError: broken on purpose",
        ),
        ("empty_tasks.py", "x = 1\n", "does not define 'Riser-v0'"),
        ("bad_import.py", "import not_a_real_dependency\n", "failed on import"),
    ],
)
def test_bad_task_modules_are_one_line_and_write_nothing(tmp_path, given, text, message):
    if text is not None:
        (tmp_path / given).write_text(text)
    done = codesign("run", "--task-module", given, *RUN, "--out", "run", cwd=tmp_path, check=False)
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert message in lines[0]
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "run").exists()


def test_a_plan_with_a_missing_task_module_writes_nothing(tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text('[base]\ntask = "Riser-v0"\ntask_module = "gone.py"\n\n[[grid]]\nseed = [0]\n')
    done = codesign("study", str(plan), "--out", "study", cwd=tmp_path, check=False)
    assert done.returncode == 1
    assert "gone.py: no such file" in done.stderr
    assert not (tmp_path / "study").exists()


def test_the_stored_module_is_absolute(place):
    import sqlite3

    with sqlite3.connect(place / "start" / "run" / "run.sqlite") as conn:
        (config,) = conn.execute("SELECT value FROM meta WHERE key = 'config'").fetchone()
    import json

    stored = json.loads(config)["task_module"]
    assert Path(stored).is_absolute()
    assert Path(stored) == (place / "mods" / "my_tasks.py").resolve()
