"""Test automation for the monorepo: one virtualenv per package, so undeclared deps fail.

Sessions: ``lint``, ``tests`` (per package), ``isolated`` (learncurve alone with only its
runtime deps), ``integration`` (cross-package tests/ with everything installed), ``ray``
(codesign's Ray backend with the ``ray`` extra), ``bench`` (every benchmark at its own
settings; not run by default) and ``bench_short`` (every benchmark on a small setting, so
that each keeps running: in CI). Every install uses constraints.txt, which pins torch to the
CPU build (a bare ``torch`` would pull a multi-GB CUDA build).

Virtualenvs are made and filled by uv when it is installed (about 8x faster than pip here),
by virtualenv and pip otherwise. uv does not read pip's configuration, so a wheel folder
given to pip by ``PIP_FIND_LINKS`` (where this machine keeps the CPU torch) is passed on.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import nox

ROOT = Path(__file__).parent
CONSTRAINTS = str(ROOT / "constraints.txt")
PACKAGES = sorted(p.parent.name for p in (ROOT / "packages").glob("*/pyproject.toml"))

nox.options.default_venv_backend = "uv|virtualenv"
# uv installs no bytecode, so where the environment sets PYTHONDONTWRITEBYTECODE every Python
# process of a session (the tests start hundreds: CLI calls, spawned workers) would compile
# torch's, numba's and the packages' sources again, 2-4 s each; the first import writes it.
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
if "PIP_FIND_LINKS" in os.environ:
    os.environ.setdefault("UV_FIND_LINKS", os.environ["PIP_FIND_LINKS"])
nox.options.sessions = ["lint", "tests", "isolated", "integration", "ray", "bench_short"]

# Each benchmark's small setting (bench_short): a figure of every kind in seconds, not one to
# quote. evosim_compat times EvoGym's side only with ``--evogym PYTHON`` (EVOGYM_PYTHON).
SHORT = {
    "ab_engine.py": ["--rounds", "1", "--tasks", "Walker-v0", "--worlds", "1"],
    "env_throughput.py": ["--steps", "20", "--repeats", "1"],
    "evosim_compat.py": ["--tasks", "Walker-v0", "--steps", "50", "--rounds", "1"],
    "first_run.py": ["--rounds", "1", "--cold-rounds", "1", "--kernels", "3"],
    "general_path.py": ["--bodies", "2", "--iterations", "2", "--rounds", "1"],
    "learncurve_bench.py": ["--repeats", "3"],
    "ppo_throughput.py": ["--iterations", "1", "--sizes", "1"],
    "sim_breakdown.py": ["--tasks", "Walker-v0", "--steps", "20", "--repeats", "1"],
    "sim_throughput.py": ["--steps", "20", "--tasks", "Walker-v0", "--repeats", "1"],
    "spring_lanes.py": ["--task", "Walker-v0"],
    "study_throughput.py": ["--rounds", "1", "--no-ray", "--budget", "6"],
}
nox.options.error_on_missing_interpreters = True


def _project(package: str) -> dict:
    with open(ROOT / "packages" / package / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["project"]


def _local_deps(package: str) -> list[str]:
    """Sibling packages that ``package`` depends on, dependencies first."""
    names = {_project(p)["name"]: p for p in PACKAGES}
    order: list[str] = []

    def visit(pkg: str) -> None:
        meta = _project(pkg)
        reqs = list(meta.get("dependencies", []))
        for extra in meta.get("optional-dependencies", {}).values():
            reqs += extra  # test extras may need siblings too (installed from the repo)
        for req in reqs:
            dist = req.split(";")[0].split("[")[0]
            for sep in "<>=!~ ":
                dist = dist.split(sep)[0]
            if dist in names and names[dist] not in order:
                visit(names[dist])
                order.append(names[dist])

    visit(package)
    return order


def install_packages(
    session: nox.Session, packages: list[str], extras: str = "", editable: bool = False
) -> None:
    """Install local packages and their local siblings with the constraints file.

    The packages named are built and installed as wheels (so their packaging is tested),
    unless ``editable``; their siblings are installed editable, from the checkout, so that
    numba's cache of voxelsim's compiled kernels, kept next to its source, is built once
    per checkout and loaded by every later session instead of compiled again in each.
    """
    wheels: list[str] = []
    siblings: list[str] = []
    for pkg in packages:
        for dep in _local_deps(pkg):
            if dep not in packages and f"./packages/{dep}" not in siblings:
                siblings.append(f"./packages/{dep}")
        wheels.append(f"./packages/{pkg}" + (f"[{extras}]" if extras else ""))
    args = [arg for path in siblings for arg in ("-e", path)]
    args += [arg for path in wheels for arg in (("-e", path) if editable else (path,))]
    session.install("-c", CONSTRAINTS, *args)


@nox.session
def lint(session: nox.Session) -> None:
    """ruff check and ruff format --check over the whole repository."""
    session.install("-c", CONSTRAINTS, "ruff")
    session.run("ruff", "check", ".")
    session.run("ruff", "format", "--check", ".")


# Packages whose tests are mostly whole runs in subprocesses, spread over every core by
# pytest-xdist (a test extra there); a file's tests stay on one process, with its fixtures.
SPREAD = {"codesign": ["-n", "auto", "--dist", "loadfile"]}


@nox.session
@nox.parametrize("package", PACKAGES)
def tests(session: nox.Session, package: str) -> None:
    """One package's tests in its own virtualenv with only its declared dependencies."""
    install_packages(session, [package], extras="test")
    session.run("pytest", f"packages/{package}/tests", *SPREAD.get(package, []), *session.posargs)


ISOLATION_CHECK = """
import importlib.metadata as md, sys
allowed = {"learncurve", "numpy", "pip", "setuptools", "wheel"}
found = {d.metadata["Name"].lower() for d in md.distributions()}
extra = found - allowed
assert not extra, f"learncurve pulled in more than numpy: {sorted(extra)}"
import learncurve
fit = learncurve.fit_curve([50, 100, 150, 200], [1.0, 1.8, 2.3, 2.6])
assert fit.identifiable, fit
forbidden = {"torch", "numba", "gymnasium"} & set(sys.modules)
assert not forbidden, f"importing learncurve imported {sorted(forbidden)}"
print("learncurve alone:", sorted(found), "->", fit.status.value, round(fit.alpha, 3))
"""


@nox.session
def isolated(session: nox.Session) -> None:
    """learncurve installed alone, as a user would: only numpy may come with it."""
    session.install("./packages/learncurve")
    session.run("python", "-c", ISOLATION_CHECK)
    session.run("python", "examples/learncurve_two_learners.py")


@nox.session
def integration(session: nox.Session) -> None:
    """Cross-package tests in tests/: repository layout, README examples, examples/."""
    install_packages(session, PACKAGES, extras="test", editable=True)
    session.run("pytest", "tests", *session.posargs)


@nox.session
def ray(session: nox.Session) -> None:
    """codesign's Ray backend on a real local Ray instance and a real two-node cluster that
    shares no folder: the ``ray`` extra installed, the tests marked ``ray`` required (not
    skipped). The other sessions stay free of Ray."""
    install_packages(session, ["codesign"], extras="test,ray")
    session.run(
        "pytest", "packages/codesign/tests", "-m", "ray", *session.posargs,
        env={"CODESIGN_REQUIRE_RAY": "1"},
    )  # fmt: skip


def _benchmarks(session: nox.Session, short: bool) -> None:
    install_packages(session, PACKAGES)
    scripts = sorted((ROOT / "benchmarks").glob("*.py"))
    missing = {s.name for s in scripts} - set(SHORT)
    if missing:
        session.error(f"noxfile.SHORT has no small setting for {', '.join(sorted(missing))}")
    evogym = os.environ.get("EVOGYM_PYTHON")
    commands = []
    for script in scripts:
        args = list(SHORT[script.name]) if short else []
        if script.name == "evosim_compat.py" and evogym:
            args += ["--evogym", evogym]
        commands.append([str(script.relative_to(ROOT)), *args, *session.posargs])
    if not short:  # the figures docs/benchmarks.md quotes: one script at a time
        for command in commands:
            session.run("python", *command)
        return
    _run_two_at_a_time(session, commands)


def _run_two_at_a_time(session: nox.Session, commands: list[list[str]]) -> None:
    """The short benchmarks two at a time (most are a single-threaded numba compile, and
    their figures are not quoted): each one's output printed whole when it ends; the
    session fails if any does."""
    import subprocess
    from concurrent.futures import ThreadPoolExecutor

    python = str(Path(session.bin) / "python")

    def run(command: list[str]) -> tuple[list[str], subprocess.CompletedProcess]:
        done = subprocess.run([python, *command], cwd=ROOT, capture_output=True, text=True)
        return command, done

    failed = []
    with ThreadPoolExecutor(max_workers=2) as pool:
        for command, done in pool.map(run, commands):
            session.log(f"python {' '.join(command)}")
            print(done.stdout, end="", flush=True)
            if done.returncode != 0:
                print(done.stderr, end="", flush=True)
                failed.append(command[0])
    if failed:
        session.error(f"benchmarks failed: {', '.join(failed)}")


@nox.session
def bench(session: nox.Session) -> None:
    """Every benchmark at its own settings: the figures docs/benchmarks.md quotes."""
    _benchmarks(session, short=False)


@nox.session
def bench_short(session: nox.Session) -> None:
    """Every benchmark on a small setting: each still runs and prints (CI)."""
    _benchmarks(session, short=True)
