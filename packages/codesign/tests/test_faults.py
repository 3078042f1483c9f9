"""Faults in files are one line naming the file, exit 1, never a traceback: a database with
damaged pages, missing or damaged controllers before a resume trains anything, undecodable
config, plan and world files, and output names the OS refuses."""

import shutil

from helpers import TINY_RUNS, codesign, exports, run_cli
from test_task_modules import module_text

from codesign import pack as packs


def one_line(result, *words):
    assert result.exit_code == 1, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    assert lines[0].startswith("Error: "), lines[0]
    assert all(w in lines[0] for w in words), lines[0]


def copy_of(whole, tmp_path, name=TINY_RUNS[3]):
    archive = tmp_path / "run.pack"
    packs.pack(whole / "runs" / name, archive)
    packs.unpack(archive, tmp_path / "run")
    return tmp_path / "run"


def test_a_database_with_damaged_pages_is_one_line(whole, tmp_path):
    run = copy_of(whole, tmp_path)
    db = run / "run.sqlite"
    data = bytearray(db.read_bytes())
    page = 4096
    for start in range(2 * page, len(data) - page, 3 * page):  # pages past the schema
        data[start : start + 64] = b"\xa5" * 64
    db.write_bytes(bytes(data))
    for args in (["show", str(run)], ["export", str(run), "--table", "curves"],
                 ["report", str(run), "--out", str(tmp_path / "rep")]):  # fmt: skip
        one_line(run_cli(*args), "damaged")


def test_missing_or_damaged_controllers_stop_a_resume_before_it_trains(tmp_path):
    from helpers import TINY, kill_when

    from codesign.store import RunStore, resume_controllers

    run = tmp_path / "run"
    args = ["run", "--task", "Walker-v0", *TINY, "--U", "12", "--workers", "1", "--log",
            "plain", "--out", str(run)]  # fmt: skip
    kill_when(args, "generation 0:", pause=0.0)  # survivors below U: controllers needed
    with RunStore.open(run, readonly=True) as store:
        needed = sorted(resume_controllers(store.conn))
    assert needed, "the killed run needs no controller to resume"
    target = run / "controllers" / needed[0]
    saved = target.read_bytes()
    target.write_bytes(saved[: len(saved) // 3])
    before = exports(run)
    one_line(run_cli("resume", str(run)), str(target), "damaged")
    target.unlink()
    one_line(run_cli("resume", str(run)), str(target), "missing")
    assert exports(run) == before  # nothing trained, nothing written
    target.write_bytes(saved)
    codesign("resume", str(run), "--workers", "1", "--quiet")


def test_undecodable_inputs_are_one_line(tmp_path):
    config = tmp_path / "run.toml"
    config.write_bytes(b"budget = 5\n# \xff\xfe\n")
    one_line(run_cli("run", "--config", str(config), "--out", str(tmp_path / "a")), "UTF-8")
    plan = tmp_path / "plan.toml"
    plan.write_bytes(b'[base]\npreset = "quick"\n# \xff\n[[grid]]\nseed = [0]\n')
    one_line(run_cli("study", str(plan), "--out", str(tmp_path / "s")), "UTF-8")
    world = tmp_path / "world.json"
    world.write_bytes(b'{"grid_width": 10, "grid_height": 3, "objects": {}} \xff')
    module = tmp_path / "mine.py"
    module.write_text(module_text().replace('world="Walker-v0.json"', f'world="{world}"'))
    one_line(run_cli("run", "--task-module", str(module), "--task", "Riser-v0", "--out",
                     str(tmp_path / "w")), "not UTF-8")  # fmt: skip
    assert not any((tmp_path / n).exists() for n in ("a", "s", "w"))


def test_output_names_the_os_refuses_are_one_line(whole, tmp_path):
    run = whole / "runs" / TINY_RUNS[0]
    long_name = str(tmp_path / ("x" * 300 + ".csv"))
    one_line(run_cli("export", str(run), "--out", long_name), "File name too long")
    one_line(run_cli("study", "--plan", "reduced", "--write-plan", long_name), "too long")
    shutil.rmtree(tmp_path, ignore_errors=True)
