"""Study plans: parsing, the cells they produce, names, TOML round trips, work bounds."""

import tomllib

import pytest
from hypothesis import given
from hypothesis import strategies as st

from codesign import plan as plans
from codesign.config import ConfigError, RunConfig, preset
from codesign.study import Work, reevaluated_bodies, run_work

EXAMPLE = """
[base]
preset = "quick"
task = "Walker-v0"

[[grid]]
schedule = ["fixed:20", "adacontrol"]
seed = [0, 1]

[[grid]]
schedule = ["adacontrol"]
r_thr = [1.04, 1.1, 1.2]
seed = [0]

[reevaluate]
iterations = 60
top = 0.25
"""


def parse(text: str) -> plans.StudyPlan:
    return plans.from_mapping(tomllib.loads(text))


def test_the_issue_example_gives_the_union_of_its_grids_without_repeats():
    plan = parse(EXAMPLE)
    names = [c.name for c in plan.cells()]
    assert names == [
        "Walker-v0-fixed20-seed0",
        "Walker-v0-fixed20-seed1",
        "Walker-v0-adacontrol-seed0",
        "Walker-v0-adacontrol-seed1",
        "Walker-v0-adacontrol-r_thr1.04-seed0",
        # r_thr 1.1 on seed 0 is the first grid's adacontrol seed 0: one run, not two
        "Walker-v0-adacontrol-r_thr1.2-seed0",
    ]
    quick = preset("quick")
    cells = {c.name: c.config for c in plan.cells()}
    assert cells["Walker-v0-fixed20-seed1"] == RunConfig.from_mapping(
        {"schedule": "fixed:20", "seed": 1}, quick
    )
    assert cells["Walker-v0-adacontrol-r_thr1.2-seed0"].r_thr == 1.2
    assert plan.reevaluate == plans.Reevaluation(60, 0.25)


def test_names_are_unique_and_say_every_setting_that_differs_from_the_base():
    plan = parse(EXAMPLE.replace("r_thr = [1.04, 1.1, 1.2]", "r_thr = [1.04]\nL = [10, 20]"))
    names = [c.name for c in plan.cells()]
    assert "Walker-v0-adacontrol-L10-r_thr1.04-seed0" in names
    assert "Walker-v0-adacontrol-r_thr1.04-seed0" in names  # L = 20 is the quick preset's
    assert len(names) == len(set(names))


def test_the_plan_survives_a_toml_round_trip():
    plan = parse(EXAMPLE)
    again = parse(plans.to_toml(plan))
    assert again == plan
    assert [c.config for c in again.cells()] == [c.config for c in plan.cells()]


@given(
    seeds=st.lists(st.integers(0, 2**31 - 1), min_size=1, max_size=4, unique=True),
    thresholds=st.lists(
        st.floats(1.0, 2.0, allow_nan=False).map(lambda x: round(x, 6)),
        min_size=1,
        max_size=3,
        unique=True,
    ),
    every=st.booleans(),
)
def test_round_trip_and_cell_count_for_any_grid(seeds, thresholds, every):
    plan = plans.StudyPlan(
        base={"preset": "quick", "budget": 12},
        grids=({"seed": tuple(seeds), "r_thr": tuple(thresholds)},),
        reevaluate=plans.Reevaluation(30, None if every else 0.5),
    )
    assert parse(plans.to_toml(plan)) == plan
    cells = plan.cells()
    assert len(cells) == len(seeds) * len(thresholds)
    assert len({c.name for c in cells}) == len(cells)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (EXAMPLE + "\n[extra]\nx = 1\n", "unknown section(s) extra"),
        ("[base]\ntask = 'Walker-v0'\n", "no [[grid]]"),
        ("[[grid]]\n", "grid 1 is empty"),
        ("[[grid]]\nseed = []\n", "empty list for 'seed'"),
        ("[[grid]]\nspeed = [1, 2]\n", "grid 1 varies 'speed', which is not a run setting"),
        ("[base]\nbudgett = 3\n[[grid]]\nseed = [0]\n", "unknown setting 'budgett'"),
        ("[base]\npreset = 'fast'\n[[grid]]\nseed = [0]\n", "unknown preset 'fast'"),
        ("[[grid]]\nschedule = ['fixed:0']\n", "grid 1 cell (schedule='fixed:0')"),
        ("[[grid]]\nseed = [0]\n[reevaluate]\ntop = 0.1\n", "iterations must be an integer"),
        ("[[grid]]\nseed = [0]\n[reevaluate]\niterations = 5\ntop = 2\n", "top must be"),
        ("[[grid]]\nseed = [0]\n[reevaluate]\niterations = 5\nevery = 1\n", "unknown key(s)"),
        ("[[grid]]\nseed = ['x']\n", "setting seed: expected int"),
    ],
)
def test_bad_plans_fail_with_one_line_naming_the_problem(text, message):
    with pytest.raises(ConfigError) as info:
        parse(text)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_a_missing_or_broken_plan_file(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        plans.load(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[[grid]\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        plans.load(bad)


def test_the_builtin_plans_have_the_paper_grid_shape():
    paper = plans.builtin("paper")
    cells = paper.cells()
    schedules = ["fixed:200", "fixed:500", "fixed:1000", "fixed:2000", "fixed:3000"]
    main = {(c.config.task, c.config.schedule, c.config.seed) for c in cells}
    for task in ("Carrier-v0", "Pusher-v0", "BridgeWalker-v0"):
        for schedule in [*schedules, "adacontrol", "fitcontrol:0.1"]:
            for seed in range(5):
                assert (task, schedule, seed) in main
    sweep = {(c.config.task, c.config.r_thr) for c in cells if c.config.schedule == "adacontrol"}
    assert {r for _, r in sweep} == {1.04, 1.07, 1.1, 1.13, 1.16, 1.2}
    assert len(cells) == 3 * 7 * 5 + 3 * 5  # r_thr = 1.1 on seed 0 is in the main grid
    assert paper.reevaluate == plans.Reevaluation(3000, 0.05)
    assert all(c.config.c_star == 3000 and c.config.budget == 1000 for c in cells)

    reduced = plans.builtin("reduced")
    small = reduced.cells()
    scale = plans.REDUCED_SCALE
    levels = sorted(int(c.config.schedule[6:]) for c in small if c.config.seed == 0
                    and c.config.schedule.startswith("fixed:"))  # fmt: skip
    assert levels == [c // scale for c in (200, 500, 1000, 2000, 3000)]
    cfg = next(c.config for c in small if c.config.schedule == "adacontrol")  # L, U, I: its own
    assert (cfg.c_star, cfg.L, cfg.U, cfg.I) == (150.0, 25, 100, 5)
    assert cfg.c_star / cfg.L == 3000 / 500
    assert cfg.U / cfg.L == 2000 / 500
    assert reduced.reevaluate.iterations == cfg.c_star
    with pytest.raises(ConfigError, match="unknown plan"):
        plans.builtin("huge")


def test_work_is_exact_for_fixed_schedules_and_bounded_for_adaptive_ones():
    base = preset("quick")  # budget 12, L 20, U 60
    reeval = plans.Reevaluation(90, 0.25)
    fixed = RunConfig.from_mapping({"schedule": "fixed:20"}, base)
    assert reevaluated_bodies(fixed, reeval) == 3
    assert run_work(fixed, reeval) == Work(12 * 21 + 3 * 91, 12 * 21 + 3 * 91, 3 * 91)
    assert run_work(fixed, None).exact
    ada = run_work(base, plans.Reevaluation(90, None))
    assert (ada.low, ada.high) == (12 * 21 + 12 * 91, 12 * 61 + 12 * 91)
    fit = RunConfig.from_mapping({"schedule": "fitcontrol:0.1"}, base)
    assert (run_work(fit, None).low, run_work(fit, None).high) == (12 * 21, 12 * 61)
