"""Bad input: one clear line, a non-zero exit, no traceback, existing results untouched."""

import sqlite3

import pytest
from helpers import codesign, run_cli


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--task", "Jumpr-v0"], "unknown task 'Jumpr-v0'; did you mean Jumper-v0"),
        (["--schedule", "sometimes"], "unknown schedule 'sometimes'"),
        (["--L", "600", "--U", "500"], "L must be <= U"),
        (["--I", "0"], "I must be >= 1"),
        (["--r-thr", "0"], "r_thr must be > 0"),
        (["--budget", "5", "--population", "25"], "must be at least the population"),
        (["--preset", "quick", "--schedule", "fixed:-3"], "fixed:<C>"),
        (["--search", "morphvae", "--vae-explore", "2"], "vae_explore must be in [0, 1]"),
        (["--search", "morphvae", "--vae-tau", "-1"], "vae_tau must be >= 0"),
    ],
)
def test_bad_settings(tmp_path, args, message):
    out = run_cli("run", *args, "--out", str(tmp_path / "r"))
    assert out.exit_code != 0
    assert message in out.output
    assert not (tmp_path / "r").exists()  # nothing was created


def test_existing_run_folder_is_never_touched(tmp_path):
    folder = tmp_path / "r"
    folder.mkdir()
    db = folder / "run.sqlite"
    db.write_bytes(b"precious")
    out = run_cli("run", "--preset", "quick", "--out", str(folder))
    assert out.exit_code != 0
    assert "codesign resume" in out.output
    assert db.read_bytes() == b"precious"
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("x")
    out = run_cli("run", "--preset", "quick", "--out", str(tmp_path / "other"))
    assert out.exit_code != 0
    assert "not empty" in out.output


def test_a_bad_folder_fails_before_the_engine_compiles(tmp_path, monkeypatch):
    """On a first run (no compiled kernels yet) a bad folder is refused at once, not after the
    minutes of compiling."""
    from codesign import engine

    def no_compile(*args, **kwargs):
        raise AssertionError("the engine was compiled for a command that must fail first")

    monkeypatch.setattr(engine, "cached_kernels", lambda: 0)
    monkeypatch.setattr(engine, "warm_up", no_compile)
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "notes.txt").write_text("x")
    for args, message in (
        (["run", "--preset", "quick", "--out", str(taken)], "not empty"),
        (["resume", str(tmp_path / "nowhere")], "nowhere"),
        (["reevaluate", str(taken)], "taken"),
    ):
        out = run_cli(*args)
        assert out.exit_code == 1, out.output
        assert message in out.output


def test_corrupt_and_foreign_databases(tmp_path):
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "run.sqlite").write_bytes(b"this is not sqlite" * 100)
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    with sqlite3.connect(foreign / "run.sqlite") as conn:
        conn.execute("CREATE TABLE meta(key TEXT, value TEXT)")
        conn.execute("INSERT INTO meta VALUES ('format', 'someone-else/3')")
    older = tmp_path / "older"
    older.mkdir()
    with sqlite3.connect(older / "run.sqlite") as conn:
        conn.execute("CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL)")
        conn.execute("INSERT INTO meta VALUES ('format', 'codesign-run/1')")
    for folder, message in (
        (older, "written by another codesign version"),
        (corrupt, "not a readable codesign database"),
        (foreign, "is not a codesign run"),
        (tmp_path / "missing", "does not exist"),
        (tmp_path, "no run.sqlite"),
    ):
        for cmd in (["resume"], ["show"], ["export"], ["reevaluate"]):
            out = run_cli(*cmd, str(folder))
            assert out.exit_code != 0, (cmd, folder)
            assert message in out.output, (cmd, folder, out.output)
    assert (corrupt / "run.sqlite").read_bytes() == b"this is not sqlite" * 100


def test_the_installed_command_prints_one_line_and_no_traceback(tmp_path):
    out = codesign("run", "--task", "Nope-v0", "--out", str(tmp_path / "r"), check=False)
    assert out.returncode == 1
    import voxelgym

    (line,) = out.stderr.strip().splitlines()
    assert line.startswith("Error: unknown task 'Nope-v0'; ")
    assert line.endswith(f"known tasks: {', '.join(voxelgym.TASKS)}")
    out = codesign("show", str(tmp_path / "nothing"), check=False)
    assert out.returncode == 1
    assert "Traceback" not in out.stderr


def test_config_file_errors_and_unknown_keys(tmp_path):
    f = tmp_path / "run.toml"
    f.write_text('preset = "quick"\nlower_budget = 3\n')
    out = run_cli("run", "--config", str(f), "--out", str(tmp_path / "r"))
    assert out.exit_code == 1
    assert "unknown setting(s): lower_budget" in out.output
    f.write_text('preset = "quick"\nL = 100\nU = 50\n')
    out = run_cli("run", "--config", str(f), "--out", str(tmp_path / "r"))
    assert "L must be <= U" in out.output
    # options on the command line win over the file
    out = run_cli(
        "run", "--config", str(f), "--U", "40", "--L", "50", "--out", str(tmp_path / "r")
    )
    assert "L must be <= U, got L=50 > U=40" in out.output
    assert not (tmp_path / "r").exists()


def test_a_failure_inside_training_is_one_line_and_logged(tmp_path, monkeypatch):
    import codesign.workers as w

    def broken(job, progress=None):
        raise FloatingPointError("the simulator exploded")

    monkeypatch.setattr(w, "run_segment", broken)
    out = run_cli(
        "run", "--preset", "quick", "--workers", "1", "--quiet", "--out", str(tmp_path / "r")
    )
    assert out.exit_code == 1
    assert "training failed: FloatingPointError: the simulator exploded" in out.output
    assert "Traceback" not in out.output
    log = (tmp_path / "r" / "errors.log").read_text()
    assert "Traceback" in log
    assert "the simulator exploded" in log


def test_a_folder_in_use_is_refused(tmp_path):
    from codesign.config import RunConfig
    from codesign.store import RunStore

    folder = tmp_path / "r"
    holder = RunStore.create(folder, RunConfig(), "test")
    holder.lock()  # as a running `codesign run` holds it
    try:
        for cmd in (["resume", str(folder)], ["reevaluate", str(folder)]):
            out = run_cli(*cmd)
            assert out.exit_code == 1
            assert "in use by another codesign process" in out.output
    finally:
        holder.close()
    out = run_cli("show", str(folder))  # reading needs no lock
    assert out.exit_code == 0, out.output


def test_folders_of_older_and_newer_versions_open(tmp_path):
    """A folder from before a table was added gets it when opened (kept data untouched); a
    table that a newer version added is left alone; a changed table is refused."""
    from synthetic import make_run

    from codesign.store import RunStore

    folder = make_run(tmp_path / "r", [{"members": [0, 1], "fitness": {0: 1.0, 1: 2.0},
                                        "alpha": {0: 1.0, 1: 2.0}, "survivors": [1],
                                        "iterations": 20}])  # fmt: skip
    db = folder / "run.sqlite"
    with sqlite3.connect(db) as conn:
        before = conn.execute("SELECT * FROM curve_points ORDER BY 1, 2, 3").fetchall()
        conn.execute("DROP TABLE ppo_stats")
        conn.execute("DROP TABLE llm_calls")
        conn.execute("CREATE TABLE from_the_future(x INTEGER)")
    with RunStore.open(folder) as store:
        assert store.ppo_stats("run") == []
        assert store.llm_calls() == []
    with sqlite3.connect(db) as conn:
        assert conn.execute("SELECT * FROM curve_points ORDER BY 1, 2, 3").fetchall() == before
        conn.execute("ALTER TABLE bodies ADD COLUMN colour TEXT")
    out = run_cli("show", str(folder))
    assert out.exit_code != 0
    assert "written by another codesign version" in out.output
