"""Run settings: presets, TOML files, validation messages."""

import pytest

from codesign.config import PRESETS, ConfigError, RunConfig, load_toml, normalise_task, preset


def test_defaults_are_the_papers():
    c = RunConfig().validate()
    assert (c.L, c.U, c.I, c.r_thr, c.c_star) == (500, 2000, 100, 1.1, 3000.0)
    assert (c.population, c.budget, c.task, c.schedule) == (25, 1000, "Carrier-v0", "adacontrol")
    assert (c.survival_start, c.min_survivors, c.eval_interval) == (0.6, 2, 50)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_presets_are_valid(name):
    assert preset(name).validate()


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ({"task": "Jumpr-v0"}, "unknown task 'Jumpr-v0'; did you mean Jumper-v0"),
        ({"task": "WingspanMaximizer-v0"}, "an alias of 'WingspanMazimizer-v0'"),
        ({"schedule": "greedy"}, "unknown schedule 'greedy'"),
        ({"schedule": "fixed:0"}, "fixed:<C> with C >= 1"),
        ({"schedule": "fixed:abc"}, "fixed:<C>"),
        ({"schedule": "fitcontrol:x"}, "fitcontrol:<delta>"),
        ({"schedule": "fitcontrol:-1"}, "delta must be >= 0"),
        ({"L": 600, "U": 500}, "L must be <= U"),
        ({"I": 0}, "I must be >= 1"),
        ({"r_thr": 0}, "r_thr must be > 0"),
        ({"budget": 10, "population": 25}, r"budget \(10\) must be at least the population"),
        ({"eval_interval": 0}, "eval_interval"),
        ({"min_survivors": 30}, "min_survivors"),
        ({"L": 20, "eval_interval": 50}, "before the first learning-curve point"),
        ({"schedule": "fixed:10", "eval_interval": 50}, "budget 10, before the first"),
        ({"c_star": 0}, "c_star must be > 0"),
        ({"survival_start": 0}, r"GA settings .*survival_start must be in \(0, 1\]"),
        ({"schedule": "fitcontrol:0.1", "fit_min": 900, "fit_max": 800}, "fit_min <= fit_max"),
        ({"search": "morphvae", "vae_tau": -1}, "MorphVAE settings .*vae_tau must be >= 0"),
        ({"search": "morphvae", "vae_explore": 2}, r"vae_explore must be in \[0, 1\]"),
        ({"mi_fit": "adam"}, "unknown mi_fit 'adam'; choose exact or gd"),
        ({"mi_fit": "gd", "mi_gd_steps": -1}, "mi_gd_steps must be an integer >= 0"),
        ({"mi_gd_learning_rate": 0}, "mi_gd_learning_rate must be a finite number > 0"),
        ({"mi_gd_init_scale": -1}, "mi_gd_init_scale must be a finite number > 0"),
    ],
)
def test_bad_settings_name_the_problem(values, match):
    with pytest.raises(ConfigError, match=match):
        RunConfig.from_mapping(values).validate()


def test_a_config_stored_before_mi_fit_existed_reads_as_the_exact_fit():
    import json

    stored = json.loads(RunConfig().to_json())
    for name in ("mi_fit", "mi_gd_steps", "mi_gd_learning_rate", "mi_gd_init_scale"):
        del stored[name]
    old = RunConfig.from_mapping(stored).validate()
    assert old == RunConfig()
    assert old.mi_estimator().kind == "exact"


def test_from_mapping_types_and_unknown_keys():
    assert RunConfig.from_mapping({"L": 10.0}).L == 10
    with pytest.raises(ConfigError, match="expected int"):
        RunConfig.from_mapping({"L": 10.5})
    with pytest.raises(ConfigError, match="unknown setting"):
        RunConfig.from_mapping({"lower": 3})


def test_toml_file_over_a_preset(tmp_path):
    f = tmp_path / "run.toml"
    f.write_text('preset = "quick"\nschedule = "fixed:30"\nseed = 4\n')
    c = load_toml(f, RunConfig()).validate()
    assert (c.task, c.schedule, c.seed, c.population) == ("Walker-v0", "fixed:30", 4, 6)
    f.write_text("L = [")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_toml(f, RunConfig())
    with pytest.raises(ConfigError, match="does not exist"):
        load_toml(tmp_path / "none.toml", RunConfig())


def test_task_names():
    assert normalise_task("voxelgym/Pusher-v0") == "Pusher-v0"
    assert normalise_task("Pusher-v0") == "Pusher-v0"
