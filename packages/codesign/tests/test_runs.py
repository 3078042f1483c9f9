"""End-to-end runs through the installed command: database contents, kill -9 and resume,
re-evaluation. Settings are tiny (see helpers.TINY); each run takes a few seconds."""

import os
import signal
import sqlite3
import subprocess
import time

import pytest
from helpers import TINY, codesign, command, exports


def table(db, sql):
    with sqlite3.connect(db) as conn:
        return conn.execute(sql).fetchall()


@pytest.mark.parametrize("task", ["Walker-v0", "Carrier-v0"])
def test_a_run_stores_everything(tmp_path, task):
    folder = tmp_path / "run"
    out = codesign("run", "--task", task, *TINY, "--seed", "3", "--out", str(folder), "--quiet")
    assert f"results: {folder}/run.sqlite" in out.stdout
    db = folder / "run.sqlite"
    assert table(db, "PRAGMA journal_mode") == [("wal",)]
    assert table(db, "SELECT value FROM meta WHERE key = 'finished'") == [("1",)]
    bodies = table(db, "SELECT id, hash, parent_id, generation, grid FROM bodies ORDER BY id")
    assert len(bodies) == 5  # --budget counts distinct bodies, the initial population included
    assert len({b[1] for b in bodies}) == 5
    assert all(b[2] is None for b in bodies[:3])
    assert all(b[2] is not None for b in bodies[3:])
    gens = table(db, "SELECT generation, evaluations, iterations_trained, cumulative_iterations "
                 "FROM generations ORDER BY generation")  # fmt: skip
    assert [g[0] for g in gens] == list(range(len(gens)))
    assert len(gens) >= 2
    cum = 0
    for g in gens:
        cum += g[2]
        assert g[3] == cum
    steps = table(db, "SELECT generation, budget, ratio, survivors FROM pseudo_steps")
    assert steps
    assert all(4 <= s[1] <= 8 for s in steps)
    evals = table(db, "SELECT generation, body_id, budget, fitness, alpha, potential, survived "
                  "FROM evaluations")  # fmt: skip
    assert {e[1] for e in evals} == {b[0] for b in bodies}
    for g, *_ in gens:
        rows = [e for e in evals if e[0] == g]
        assert len(rows) == 3  # the whole population, survivors included
        assert sum(e[6] for e in rows) >= 2  # at least min_survivors survive
    # every body has curve points up to its training budget, a committed controller file
    # and an evaluation episode with the actuation energy
    ctrl = dict(table(db, "SELECT body_id, budget FROM controllers WHERE kind = 'run'"))
    files = table(db, "SELECT file FROM controllers")
    assert all((folder / "controllers" / f).is_file() for (f,) in files)
    assert len(list((folder / "controllers").iterdir())) == len(files)
    for b, budget in ctrl.items():
        its = [r[0] for r in table(db, f"SELECT iteration FROM curve_points WHERE body_id={b}")]
        assert its
        assert max(its) <= budget
        energy = table(db, f"SELECT energy, steps FROM episodes WHERE body_id={b}")
        assert energy
        assert all(e > 0 and s > 0 for e, s in energy)
        # PPO's diagnostics for every iteration the body trained, 0..budget
        stats = table(db, "SELECT iteration, approx_kl, clip_fraction, entropy FROM ppo_stats "
                      f"WHERE body_id={b} AND kind='run' ORDER BY iteration")  # fmt: skip
        assert [r[0] for r in stats] == list(range(budget + 1))
        assert all(kl >= 0 and 0 <= clip <= 1 and ent > 0 for _, kl, clip, ent in stats)
    shown = codesign("show", str(folder)).stdout
    assert "best fitness" in shown
    assert "finished" in shown
    assert "best body's PPO" in shown
    ppo = codesign("export", str(folder), "--table", "ppo").stdout.splitlines()
    assert ppo[0] == "body_id,kind,iteration,policy_loss,value_loss,entropy,approx_kl," \
        "clip_fraction,explained_variance"  # fmt: skip
    assert len(ppo) == 1 + sum(budget + 1 for budget in ctrl.values())


def _wait_for(proc, needle, lines):
    for line in proc.stderr:
        lines.append(line)
        if needle(line):
            return
    raise AssertionError("run ended before the kill point:\n" + "".join(lines))


@pytest.mark.parametrize(
    ("search", "mi_fit"), [("ga", "exact"), ("morphvae", "exact"), ("ga", "gd")]
)
def test_kill_9_and_resume_equals_an_uninterrupted_run(tmp_path, search, mi_fit):
    # 8 bodies make three generations: the kill 1 s after "generation 0:" lands mid-run even
    # on a fast machine (with 5 bodies, CI once saw the run finish within that second)
    args = ["--task", "Walker-v0", *TINY, "--budget", "8", "--seed", "1", "--workers", "1",
            "--log", "plain", "--search", search, "--mi-fit", mi_fit]  # fmt: skip
    whole = tmp_path / "whole"
    codesign("run", *args, "--out", str(whole))
    folder = tmp_path / "killed"
    kills = [
        lambda line: "starting" in line,  # during the very first segment: nothing committed
        lambda line: "generation 0:" in line,  # generation 1 has started, some of it stored
    ]
    seen: list[str] = []
    for i, point in enumerate(kills):
        verb = ["run", *args, "--out", str(folder)] if i == 0 else ["resume", str(folder)]
        proc = subprocess.Popen(
            [*command(), *verb, *([] if i == 0 else ["--workers", "1", "--log", "plain"])],
            stderr=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            text=True,
        )
        with proc:
            _wait_for(proc, point, seen)
            time.sleep(1.0)
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
    db = folder / "run.sqlite"
    assert table(db, "SELECT value FROM meta WHERE key='finished'") == [("0",)]
    done = codesign("resume", str(folder), "--workers", "1", "--quiet")
    assert "done:" in done.stdout
    assert exports(folder) == exports(whole)  # same bodies, curves, decisions, iterations
    assert codesign("resume", str(folder), "--quiet").returncode == 0  # finished: no-op replay
    assert exports(folder) == exports(whole)


def test_reevaluate_measures_true_potential_and_resumes(tmp_path):
    folder = tmp_path / "run"
    codesign("run", "--task", "Walker-v0", *TINY, "--out", str(folder), "--quiet")
    out = codesign("reevaluate", str(folder), "--iterations", "6", "--top", "0.4", "--quiet")
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("body ")]
    assert len(lines) == 2  # ceil(0.4 * 5)
    db = folder / "run.sqlite"
    rows = table(db, "SELECT body_id, iterations, fitness, potential FROM reevaluations")
    assert len(rows) == 2
    assert all(r[1] == 6 for r in rows)
    for line, (body, _, best, _) in zip(sorted(lines), sorted(rows), strict=True):
        assert line.startswith(f"body {body}: true potential {best:.4f} (best return in 6 ")
    curves = table(db, "SELECT DISTINCT body_id FROM curve_points WHERE kind = 'reeval'")
    assert sorted(c[0] for c in curves) == sorted(r[0] for r in rows)
    before = exports(folder)
    again = codesign("reevaluate", str(folder), "--iterations", "6", "--top", "0.4", "--quiet")
    assert again.stdout == out.stdout
    assert exports(folder) == before
    bad = codesign("reevaluate", str(folder), "--iterations", "7", check=False)
    assert bad.returncode == 1
    assert "re-evaluated with 6 iterations" in bad.stderr
    assert "true_potential" in before["bodies"]


@pytest.mark.parametrize("task", ["Climber-v0", "Jumper-v0", "Catcher-v0"])
def test_a_quick_run_on_a_climbing_a_jumping_and_a_catching_task(tmp_path, task):
    """Any registered task runs end to end (Catcher with its layout redrawn at every reset),
    and render frames the robot (the camera follows it up the chimney)."""
    folder = tmp_path / task
    done = codesign("run", "--task", task, *TINY, "--workers", "1", "--quiet",
                    "--out", str(folder))  # fmt: skip
    assert "done: 5 bodies" in done.stdout
    shown = codesign("show", str(folder)).stdout
    assert task in shown
    gif = tmp_path / "best.gif"
    codesign("render", str(folder), "--best", "--out", str(gif))
    assert gif.stat().st_size > 1000
