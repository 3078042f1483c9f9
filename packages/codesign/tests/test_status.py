"""True status: ``study show`` tells a run in flight (its lock held) from one that stopped or
failed and gives the resume command; conflicting flags and options of a search the run does
not use are refused in one line."""

import fcntl

from helpers import TINY, TINY_RUNS, kill_study_mid_way, run_cli


def test_study_show_tells_stopped_failed_and_running_runs(plan_file, tmp_path):
    folder = tmp_path / "study"
    kill_study_mid_way(plan_file, folder)
    shown = run_cli("study", "show", str(folder))
    assert shown.exit_code == 0, shown.output
    assert "running" not in shown.output  # the study process is dead: nothing runs
    assert "stopped" in shown.output or "pending" in shown.output
    assert f"continue with `codesign study resume {folder}`" in shown.output
    stopped = [r for r in (folder / "runs").iterdir() if (r / "run.sqlite").exists()]
    failed = stopped[0]
    (failed / "errors.log").write_text("WorkerError: a worker died (signal 9)\ntraceback...\n")
    again = run_cli("study", "show", str(folder)).output
    assert f"{failed.name} failed: WorkerError: a worker died (signal 9)" in again
    with open(stopped[-1] / ".lock", "w") as held:  # as a resuming process holds it
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        row = next(line for line in run_cli("study", "show", str(folder)).output.splitlines()
                   if stopped[-1].name in line)  # fmt: skip
        assert "running" in row


def test_conflicting_flags_and_other_searches_options_are_refused(whole, tmp_path):
    run = whole / "runs" / TINY_RUNS[0]
    both = run_cli("reevaluate", str(run), "--all", "--body", "1")
    assert both.exit_code == 2
    assert "not --all and --body" in both.output
    top = run_cli("reevaluate", str(run), "--top", "0.5", "--body", "1")
    assert "not --body and --top" in top.output
    out = tmp_path / "run"
    for args, flag, search in ((["--vae-tau", "2"], "--vae-tau", "morphvae"),
                               (["--llm-model", "m"], "--llm-model", "laser")):  # fmt: skip
        result = run_cli("run", "--task", "Walker-v0", *TINY, *args, "--out", str(out))
        assert result.exit_code == 1
        line = result.output.strip()
        assert f"{flag} ({flag[2:].replace('-', '_')}) is a setting of search {search}" in line
        assert "this run's search is ga" in line
        assert not out.exists()
