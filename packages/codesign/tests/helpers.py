"""Shared test helpers: the installed command, tiny run settings, CSV exports."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

# Small enough for CI (a few seconds of PPO per generation), large enough to have several
# generations, several training segments per generation and curve points in each.
TINY = [
    "--budget", "5", "--population", "3", "--L", "4", "--U", "8", "--I", "2",
    "--c-star", "12", "--eval-interval", "2", "--checkpoint-every", "4",
]  # fmt: skip


def command() -> list[str]:
    """The installed ``codesign`` script of this interpreter's environment."""
    script = Path(sys.executable).parent / "codesign"
    return [str(script)] if script.exists() else [sys.executable, "-m", "codesign"]


def codesign(*args: str, check: bool = True, timeout: float = 600, cwd=None,
             env: dict | None = None) -> subprocess.CompletedProcess:  # fmt: skip
    """The installed command in a process of its own (in ``cwd``, with ``env`` added)."""
    import os

    out = subprocess.run([*command(), *args], capture_output=True, text=True, timeout=timeout,
                         cwd=cwd, env={**os.environ, **(env or {})})  # fmt: skip
    if check and out.returncode != 0:
        raise AssertionError(f"codesign {' '.join(args)} failed:\n{out.stdout}\n{out.stderr}")
    return out


def run_cli(*args: str):
    """The ``codesign`` command run in this process (click's runner): its result."""
    from click.testing import CliRunner

    from codesign.cli import main

    return CliRunner().invoke(main, list(args))


def export(folder: Path, table: str) -> str:
    """``codesign export FOLDER --table TABLE``'s output, from the command run in this process
    (the tests compare hundreds of exports; a process each would cost seconds apiece)."""
    out = run_cli("export", str(folder), "--table", table)
    if out.exit_code != 0:
        raise AssertionError(f"codesign export {folder} --table {table} failed:\n{out.output}")
    return out.stdout


def exports(folder: Path) -> dict[str, str]:
    return {t: export(folder, t) for t in ("bodies", "curves", "ppo", "steps", "generations")}


# A study of the TINY settings: two schedules x two seeds, two bodies of each re-evaluated.
TINY_PLAN = """
[base]
task = "Walker-v0"
budget = 5
population = 3
L = 4
U = 8
I = 2
c_star = 12.0
eval_interval = 2
checkpoint_every = 4

[[grid]]
schedule = ["fixed:4", "adacontrol"]
seed = [0, 1]

[reevaluate]
iterations = 6
top = 0.4
"""
TINY_RUNS = [
    "Walker-v0-fixed4-seed0",
    "Walker-v0-fixed4-seed1",
    "Walker-v0-adacontrol-seed0",
    "Walker-v0-adacontrol-seed1",
]


def study_exports(folder: Path) -> dict[str, dict[str, str]]:
    """Every run's CSV exports, by run name."""
    return {run.name: exports(run) for run in sorted((folder / "runs").iterdir())}


def kill_when(args: list[str], needle: str, cwd=None, pause: float = 0.5) -> None:
    """Run ``codesign ARGS`` (with ``--log plain`` among them) and kill -9 it ``pause``
    seconds after a line containing ``needle``; fail if it ends before that line."""
    import os
    import signal
    import time

    proc = subprocess.Popen([*command(), *args], cwd=cwd, stderr=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, text=True)  # fmt: skip
    seen = []
    with proc:
        for line in proc.stderr:
            seen.append(line)
            if needle in line:
                break
        else:
            raise AssertionError(f"codesign ended before {needle!r}:\n" + "".join(seen))
        time.sleep(pause)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()


def kill_study_mid_way(plan_file: Path, folder: Path) -> None:
    """Start a study of ``plan_file`` on two workers and kill -9 it once a run has committed
    its first generation, while the others are mid-way."""
    kill_when(["study", str(plan_file), "--out", str(folder), "--workers", "2", "--log",
               "plain"], "generation 0:")  # fmt: skip


def exports_from(folder: Path, cwd, env: dict | None = None) -> dict[str, str]:
    """Every export of a run, each read by a `codesign export` process started in ``cwd``
    (this process never imports a run's task module)."""
    tables = ("bodies", "curves", "ppo", "steps", "generations")
    return {t: codesign("export", str(folder), "--table", t, cwd=cwd, env=env).stdout
            for t in tables}  # fmt: skip
