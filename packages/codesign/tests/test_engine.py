"""The engine's compiled-code cache as codesign reports and prepares it."""

from click.testing import CliRunner

from codesign import engine
from codesign.cli import main


def test_an_empty_numba_cache_is_seen_and_located(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    folder = engine.cache_dir()
    assert str(folder).startswith(str(tmp_path))
    assert folder.parts[-1] == "voxelsim"  # numba mirrors the package's path under the root
    assert engine.cached_kernels() == 0
    (folder).mkdir(parents=True)
    (folder / "_kernels._narrow-1.py311.nbi").write_bytes(b"")
    assert engine.cached_kernels() == 1


def test_doctor_reports_versions_caches_and_cores(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    out = CliRunner().invoke(main, ["doctor"])
    assert out.exit_code == 0
    assert "codesign" in out.output
    assert "voxelsim" in out.output
    assert f"engine cache   {engine.cache_dir()}" in out.output
    assert "the first run compiles" in out.output
    assert "cores" in out.output


def test_the_warm_up_steps_the_engine():
    assert engine.warm_up() > 0
