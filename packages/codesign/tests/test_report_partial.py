"""Reports on partial data: a run with no committed generation, a run killed with kill -9
in its first segment, and a study with a cell that has no results, each give a report whose
sections say what is missing, and never a traceback."""

from helpers import TINY, kill_when, run_cli
from synthetic import make_run


def test_a_run_without_a_generation_gets_a_report_that_says_so(tmp_path):
    folder = make_run(tmp_path / "r", [])
    result = run_cli("report", str(folder), "--out", str(tmp_path / "report"))
    assert result.exit_code == 0, result.output
    md = (tmp_path / "report" / "report.md").read_text()
    assert md.count("*Not available: no run has committed a generation yet*") >= 5
    assert "Traceback" not in result.output


def test_report_of_a_run_killed_in_its_first_segment(tmp_path):
    folder = tmp_path / "run"
    args = ["run", "--task", "Walker-v0", *TINY, "--workers", "1", "--log", "plain", "--out",
            str(folder)]  # fmt: skip
    kill_when(args, "starting")
    result = run_cli("report", str(folder), "--out", str(tmp_path / "report"))
    assert result.exit_code == 0, result.output
    assert "Not available" in (tmp_path / "report" / "report.md").read_text()


def test_a_study_with_a_cell_without_results_is_reported_as_far_as_it_goes(whole, tmp_path):
    import shutil

    study = tmp_path / "study"
    shutil.copytree(whole, study, ignore=shutil.ignore_patterns(".lock", "cache"))
    shutil.rmtree(study / "runs" / "Walker-v0-adacontrol-seed1")  # e.g. a failed cell
    result = run_cli("report", str(study), "--out", str(tmp_path / "report"))
    assert result.exit_code == 0, result.output
    md = (tmp_path / "report" / "report.md").read_text()
    assert "without results yet" in md
    assert f"{study}: Walker-v0-adacontrol-seed1" in md
    assert md.count("- `") == 3
