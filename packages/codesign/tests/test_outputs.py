"""No command writes onto a result: outputs that are a run's database, lie in a run or
study folder, or exist (without --force) are refused in one line before any work, and the
folder is left as it was."""

import hashlib

from helpers import TINY_RUNS, run_cli


def digest(folder):
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and not p.name.startswith(".")
            and not p.name.endswith(("-wal", "-shm"))}  # fmt: skip


def refused(result, *words):
    assert result.exit_code != 0, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    assert all(w in lines[0] for w in words), lines[0]


def test_outputs_never_land_on_a_result(whole, tmp_path):
    run = whole / "runs" / TINY_RUNS[0]
    db = run / "run.sqlite"
    before = digest(whole)
    refused(run_cli("export", str(run), "--table", "steps", "--out", str(db)), "inside")
    refused(run_cli("export", str(run), "--out", str(db), "--force"), "inside")
    refused(run_cli("study", "--plan", "reduced", "--write-plan", str(db)), "inside")
    refused(run_cli("study", "--plan", "reduced", "--write-plan", str(whole / "plan.toml"),
                    "--force"), "inside")  # fmt: skip
    refused(run_cli("render", str(run), "--bodies", "2", "--out", str(run / "top.png")),
            "inside")  # fmt: skip
    refused(run_cli("report", str(run), "--out", str(run)), "inside")
    refused(run_cli("report", str(run), "--out", str(whole / "runs")), "inside")
    copy = tmp_path / "copy.sqlite"
    copy.write_bytes(db.read_bytes())
    refused(run_cli("export", str(run), "--out", str(copy), "--force"), "SQLite database")
    assert copy.read_bytes() == db.read_bytes()
    assert digest(whole) == before


def test_existing_outputs_need_force_and_missing_folders_are_one_line(whole, tmp_path):
    run = whole / "runs" / TINY_RUNS[0]
    plan = tmp_path / "plan.toml"
    plan.write_text("mine\n")
    refused(run_cli("study", "--plan", "reduced", "--write-plan", str(plan)), "exists", "--force")
    assert plan.read_text() == "mine\n"
    assert (
        run_cli("study", "--plan", "reduced", "--write-plan", str(plan), "--force").exit_code == 0
    )
    assert "[[grid]]" in plan.read_text()
    csv = tmp_path / "bodies.csv"
    assert run_cli("export", str(run), "--out", str(csv)).exit_code == 0
    refused(run_cli("export", str(run), "--out", str(csv)), "exists")
    assert run_cli("export", str(run), "--out", str(csv), "--force").exit_code == 0
    refused(run_cli("export", str(run), "--out", str(tmp_path / "no" / "b.csv")), "does not exist")
    refused(run_cli("study", "--plan", "reduced", "--write-plan", str(tmp_path / "no" / "p.toml")),
            "does not exist")  # fmt: skip
    refused(run_cli("render", str(run), "--bodies", "2", "--out", str(tmp_path / "no" / "a.png")),
            "does not exist")  # fmt: skip


def test_render_checks_its_flags_and_extension_before_simulating(whole, tmp_path):
    run = whole / "runs" / TINY_RUNS[0]
    refused(run_cli("render", str(run), "--best", "--out", str(tmp_path / "robot.txt")), ".gif")
    refused(run_cli("render", str(run), "--bodies", "2", "--out", str(tmp_path / "t.gif")), ".png")
    both = run_cli("render", str(run), "--best", "--body", "1", "--out", str(tmp_path / "r.gif"))
    assert both.exit_code == 2
    assert "not both" in both.output
    assert list(tmp_path.iterdir()) == []


def test_report_writes_a_new_folder_or_with_force_and_counts_a_run_once(whole, tmp_path):
    run = whole / "runs" / TINY_RUNS[2]
    out = tmp_path / "report"
    missing = run_cli("report", str(tmp_path / "absent"), "--out", str(out))
    assert missing.exit_code == 1
    assert not out.exists()  # a failed report leaves no folder
    twice = run_cli("report", str(run), str(run), str(whole), "--out", str(out))
    assert twice.exit_code == 0, twice.output
    listed = [line for line in (out / "report.md").read_text().splitlines()
              if line.startswith("- `")]  # fmt: skip
    assert len(listed) == len(TINY_RUNS)  # the run given twice and through its study: once
    refused(run_cli("report", str(run), "--out", str(out)), "not empty", "--force")
    assert run_cli("report", str(run), "--out", str(out), "--force").exit_code == 0
