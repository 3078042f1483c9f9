"""Repository contracts: package layout, static versions, README commands, README examples."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
import tomllib
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIRS = sorted(p.parent for p in (ROOT / "packages").glob("*/pyproject.toml"))
FENCE = re.compile(r"```(\w*)\n(.*?)```", re.S)


def project(pkg_dir: Path) -> dict:
    with open(pkg_dir / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["project"]


def pyproject(pkg_dir: Path) -> dict:
    with open(pkg_dir / "pyproject.toml", "rb") as f:
        return tomllib.load(f)


def import_name(pkg_dir: Path) -> str:
    """The module the wheel ships (``src/<name>``): the distribution's name with
    underscores, or the alias a package provides (evogym-alias ships ``evogym``)."""
    wheel = pyproject(pkg_dir).get("tool", {}).get("hatch", {}).get("build", {})
    packages = wheel.get("targets", {}).get("wheel", {}).get("packages", [])
    return Path(packages[0]).name if packages else project(pkg_dir)["name"].replace("-", "_")


def default_install(pkg_dir: Path) -> bool:
    """Whether the README's install puts the package in (``[tool.monorepo] default-install``:
    false for evogym-alias, whose top-level ``evogym`` would overwrite a real EvoGym's)."""
    return pyproject(pkg_dir).get("tool", {}).get("monorepo", {}).get("default-install", True)


def test_there_are_packages():
    assert PACKAGE_DIRS, "no packages/*/pyproject.toml found"


@pytest.mark.parametrize("pkg_dir", PACKAGE_DIRS, ids=lambda p: p.name)
def test_package_layout(pkg_dir):
    name = import_name(pkg_dir)
    for rel in ("README.md", "CHANGELOG.md", f"src/{name}/__init__.py", f"src/{name}/py.typed"):
        assert (pkg_dir / rel).is_file(), f"{pkg_dir.name} lacks {rel}"
    assert list((pkg_dir / "tests").glob("test_*.py")), f"{pkg_dir.name} has no tests"
    meta = project(pkg_dir)
    assert "version" in meta, "versions are static in pyproject.toml"
    assert "dynamic" not in meta or "version" not in meta["dynamic"]


@pytest.mark.parametrize("pkg_dir", PACKAGE_DIRS, ids=lambda p: p.name)
def test_installed_version_matches_pyproject_and_changelog(pkg_dir):
    version = project(pkg_dir)["version"]
    module = importlib.import_module(import_name(pkg_dir))
    assert module.__version__ == version
    assert f"## {version}" in (pkg_dir / "CHANGELOG.md").read_text()


@pytest.mark.parametrize("pkg_dir", PACKAGE_DIRS, ids=lambda p: p.name)
def test_readme_python_examples_run(pkg_dir, tmp_path, monkeypatch):
    """Every ```python block of a package README runs (they are the documented API)."""
    blocks = [
        code
        for lang, code in FENCE.findall((pkg_dir / "README.md").read_text())
        if lang == "python"
    ]
    assert blocks, f"{pkg_dir.name}/README.md shows no python example"
    monkeypatch.chdir(tmp_path)
    for code in blocks:  # each in a module of its own (dataclasses look their module up)
        module = types.ModuleType("__readme__")
        monkeypatch.setitem(sys.modules, "__readme__", module)
        exec(compile(code, f"{pkg_dir.name}/README.md", "exec"), module.__dict__)


def readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    return [code.strip() for lang, code in FENCE.findall(text) if lang in ("bash", "sh")]


def test_ci_runs_exactly_the_readme_test_command():
    commands = readme_commands()
    test_cmd = [c for c in commands if c.endswith("&& nox")]
    assert len(test_cmd) == 1, f"README must show one test command ending in '&& nox': {commands}"
    ci = (ROOT / ".ci" / "run").read_text()
    assert test_cmd[0] in ci.splitlines()


def test_readme_commands_use_the_constraints_file():
    for cmd in readme_commands():
        if "pip install" in cmd:
            assert "-c constraints.txt" in cmd, f"unconstrained install in README: {cmd}"


@pytest.mark.parametrize("script", sorted((ROOT / "examples").glob("*.py")), ids=lambda p: p.name)
def test_examples_run(script):
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, cwd=ROOT, timeout=600
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip(), f"{script.name} printed nothing"


def test_readme_main_command_installs_every_package_and_runs_the_quick_preset():
    main = [c for c in readme_commands() if "pip install" in c and "codesign run" in c]
    assert main == [
        "python -m pip install -c constraints.txt -r requirements.txt"
        " && codesign run --preset quick"
    ]
    listed = [
        line.strip()
        for line in (ROOT / "requirements.txt").read_text().splitlines()
        if line.strip() and not line.startswith("#")
    ]
    assert sorted(listed) == sorted(f"./packages/{p.name}" for p in PACKAGE_DIRS
                                    if default_install(p))  # fmt: skip


def test_quick_preset_runs_through_the_installed_command(tmp_path):
    script = Path(sys.executable).parent / "codesign"
    out = tmp_path / "quick"
    done = subprocess.run(
        [str(script), "run", "--preset", "quick", "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr
    assert f"results: {out}/run.sqlite" in done.stdout
    assert (out / "run.sqlite").is_file()


DOC_PLANS = sorted((ROOT / "docs" / "reproduction").glob("*.toml"))


@pytest.mark.parametrize("path", DOC_PLANS, ids=lambda p: p.name)
def test_the_study_plans_in_the_docs_load(path):
    from codesign import plan as plans

    assert plans.load(path).cells(), f"{path.name} has no runs"


def test_the_reduced_adacontrol_plan_is_the_reduced_studys_paper_rule_adacontrol_runs():
    """docs/reproduction.md replays these runs as the reduced study's: same configs."""
    from codesign import plan as plans

    path = ROOT / "docs" / "reproduction" / "reduced-adacontrol.toml"
    subset = {c.name: c.config for c in plans.load(path).cells()}
    reduced = {c.name: c.config for c in plans.builtin("reduced").cells()}
    assert subset
    for name, cfg in subset.items():
        assert reduced[name] == cfg, name
    assert sorted(subset) == sorted(
        name for name, cfg in reduced.items()
        if cfg.schedule == "adacontrol" and cfg.mi_rule == "paper" and cfg.r_thr == 1.1
    )  # fmt: skip


def test_the_paper_scale_tasks_plan_is_issue_42s_runs_in_task_order():
    """The paper-scale study kept as a pack: per task AdaControl under the learners rule,
    fixed:500 and (Pusher, BridgeWalker) AdaControl under the paper's rule, each the paper
    preset at 100 bodies and seed 0, as `codesign run` makes it; the top 5 % re-evaluated
    with 3000 iterations; cells in the order Carrier, Pusher, BridgeWalker."""
    from codesign import plan as plans
    from codesign.config import RunConfig, preset

    plan = plans.load(ROOT / "docs" / "reproduction" / "paper-scale-tasks.toml")
    assert plan.reevaluate == plans.Reevaluation(iterations=3000, top=0.05)
    expected = [
        ("Carrier-v0", "adacontrol", "learners"),
        ("Carrier-v0", "fixed:500", None),
        *[(task, *kind) for task in ("Pusher-v0", "BridgeWalker-v0")
          for kind in (("adacontrol", "learners"), ("adacontrol", "paper"), ("fixed:500", None))],
    ]  # fmt: skip
    cells = plan.cells()
    assert len(cells) == len(expected)
    for cell, (task, schedule, rule) in zip(cells, expected, strict=True):
        values = {"task": task, "schedule": schedule, "budget": 100, "seed": 0}
        if rule is not None:
            values["mi_rule"] = rule
        assert cell.config == RunConfig.from_mapping(values, preset("paper")).validate()
