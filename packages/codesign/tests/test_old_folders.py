"""Run folders written before the registries and the one worker engine (commit ed59af5) still
open and resume, and give the bytes of a run made now.

``data/run-ed59af5-killed``: ``codesign run --task Walker-v0 <TINY> --seed 6 --workers 1``
by that commit, killed with SIGKILL after its first generation (its WAL checkpointed into
the database, as a clean close leaves it)."""

import shutil
from pathlib import Path

from helpers import TINY, codesign, exports

OLD = Path(__file__).parent / "data" / "run-ed59af5-killed"


def test_an_old_killed_run_resumes_to_a_new_runs_results(tmp_path):
    folder = tmp_path / "old"
    shutil.copytree(OLD, folder)
    shown = codesign("show", str(folder)).stdout
    assert "Walker-v0 / ga / adacontrol (seed 6)" in shown
    done = codesign("resume", str(folder), "--workers", "2", "--quiet")
    assert "done: 5 bodies" in done.stdout
    fresh = tmp_path / "fresh"
    codesign("run", "--task", "Walker-v0", *TINY, "--seed", "6", "--workers", "1", "--quiet",
             "--out", str(fresh))  # fmt: skip
    assert exports(folder) == exports(fresh)


# ``codesign run --task Walker-v0 <TINY> --schedule fitcontrol:0.1 --fit-min 4 --fit-max 8
# --fit-increment 2 --search morphvae --vae-tau 0.7 --seed 3 --workers 1`` by commit 649298d
# (the last whose RunConfig held every kind's settings as fields of its own), killed with
# SIGKILL after its first generation, its WAL checkpointed
FLAT = Path(__file__).parent / "data" / "run-649298d-fitcontrol-killed"
FLAT_ARGS = ["--schedule", "fitcontrol:0.1", "--fit-min", "4", "--fit-max", "8",
             "--fit-increment", "2", "--search", "morphvae", "--vae-tau", "0.7",
             "--seed", "3"]  # fmt: skip


def test_a_folder_with_every_kind_s_settings_flat_loads_and_resumes(tmp_path):
    """Its stored config names AdaControl's and LASeR's settings too (a fitcontrol run with
    MorphVAE): it loads into the kinds it selects, and resumes to a new run's results."""
    from codesign.schedules import FitControlSettings
    from codesign.searches import MorphVAESettings
    from codesign.store import RunStore

    folder = tmp_path / "old"
    shutil.copytree(FLAT, folder)
    with RunStore.open(folder, readonly=True) as store:
        cfg = store.config
    assert cfg.schedule_settings == FitControlSettings(fit_increment=2, fit_min=4, fit_max=8)
    assert cfg.search_settings == MorphVAESettings(vae_tau=0.7)
    assert "fitcontrol:0.1" in codesign("show", str(folder)).stdout
    codesign("resume", str(folder), "--workers", "1", "--quiet")
    fresh = tmp_path / "fresh"
    codesign("run", "--task", "Walker-v0", *TINY, *FLAT_ARGS, "--workers", "1", "--quiet",
             "--out", str(fresh))  # fmt: skip
    assert exports(folder) == exports(fresh)
