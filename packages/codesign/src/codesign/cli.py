"""The ``codesign`` command: run, resume, reevaluate, show and export co-design studies."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import click

from adacontrol.mi import MI_FITS, MI_RULES
from codesign.config import (
    PRESETS,
    ConfigError,
    RunConfig,
    load_toml,
    normalise_task,
    preset,
)
from codesign.errors import StoreError, WorkerError
from codesign.inspect_run import EXPORT_TABLES
from codesign.schedules import SCHEDULES, syntaxes
from codesign.searches import SEARCHES, check_search_settings
from codesign.store import RunStore

EXPECTED = (ConfigError, StoreError, WorkerError)


def _wide_console():
    """A rich console; off a terminal wide enough that run names are not cut."""
    from rich.console import Console

    return Console() if sys.stdout.isatty() else Console(width=200)


def _prepare_engine(quiet: bool) -> None:
    """Compile the engine in this process before workers start, when numba has no cache yet
    (a first run): one compilation instead of one per worker, with the kernel being compiled
    on screen meanwhile."""
    from codesign import engine

    if engine.cached_kernels() > 0:
        return
    text = "compiling the engine (first run only, a minute or two)"
    if quiet:
        engine.warm_up()
        return
    if sys.stderr.isatty():
        from rich.console import Console

        with Console(stderr=True).status(text) as status:

            def show(name: str, count: int) -> None:
                of = f" of about {engine.COLD_KERNELS}" if count <= engine.COLD_KERNELS else ""
                status.update(f"{text}: kernel {count}{of}, {name.rsplit('.', 1)[-1]}")

            seconds = engine.warm_up(on_kernel=show)
    else:
        click.echo(f"{text}...", err=True)
        seconds = engine.warm_up()
    click.echo(f"engine compiled in {seconds:.0f} s (cached in {engine.cache_dir()})", err=True)


def _check_run_folder(folder) -> None:
    """Open and close a run folder for writing: a missing, corrupt, foreign or read-only one
    fails in one line before the engine compiles (without writing: the check opens it
    read-only once write access is confirmed)."""
    try:
        RunStore.check_writable(folder)
        with RunStore.open(folder, readonly=True) as store:
            store.check_controllers()
    except StoreError as exc:
        _fail(exc)


def _workers(value: int | None) -> int:
    return int(value) if value else (os.cpu_count() or 1)


def _reporter(quiet: bool, log: str):
    from codesign.progress import reporter

    return reporter("quiet" if quiet else log)


def _fail(exc: Exception):
    raise click.ClickException(str(exc)) from None


def _write_text(path: Path, text: str) -> None:
    """Write an output file whole (a temporary file beside it, then renamed), or one line."""
    tmp = path.with_name(f".{path.name}.partial")
    try:
        tmp.write_text(text)
        tmp.replace(path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise StoreError(f"cannot write {path}: {exc.strerror}") from None


def _interrupted(folder) -> None:
    click.echo(
        f"\ninterrupted: everything committed is kept; continue with `codesign resume {folder}`",
        err=True,
    )
    sys.exit(130)


class _Main(click.Group):
    """The ``codesign`` command: an OS or data error anywhere below (a file that cannot be
    written, a damaged database, an undecodable file) is one line naming it, exit 1."""

    def invoke(self, ctx: click.Context):
        import sqlite3

        try:
            return super().invoke(ctx)
        except OSError as exc:
            where = f"{exc.filename}: " if exc.filename else ""
            raise click.ClickException(f"{where}{exc.strerror or exc}") from None
        except sqlite3.DatabaseError as exc:
            raise click.ClickException(
                f"a run database is damaged ({exc}); restore the run folder from a copy or a "
                "pack (codesign study pack)"
            ) from None
        except UnicodeDecodeError as exc:
            raise click.ClickException(
                f"an input file is not UTF-8 text (byte {exc.start}: {exc.reason})"
            ) from None


@click.group(cls=_Main)
@click.version_option(package_name="codesign")
def main() -> None:
    """Co-design of voxel soft robots: a GA over bodies, PPO for their brains, and a
    control-learning schedule (AdaControl or a baseline) deciding how long each body trains."""


def _progress_options(f):
    f = click.option("--quiet", is_flag=True, help="Print only the final line.")(f)
    f = click.option(
        "--log",
        type=click.Choice(["auto", "rich", "plain"]),
        default="auto",
        show_default=True,
        help="Progress display: live (rich), one line per step (plain, for batch jobs), "
        "or rich on a terminal and plain otherwise (auto).",
    )(f)
    f = click.option(
        "--workers",
        type=click.IntRange(min=1),
        default=None,
        help="Worker processes (default: all cores).",
    )(f)
    return f


class _RunCommand(click.Command):
    """``codesign run``: its schedule and search options are read from the registries each
    time the command parses or shows help, so a kind registered later appears as well."""

    def get_params(self, ctx: click.Context) -> list[click.Parameter]:
        params = super().get_params(ctx)
        return params[:1] + _registry_options() + params[1:]  # after --task


def _registry_options() -> list[click.Option]:
    """``--schedule``, ``--search`` and each registered kind's own settings."""
    defaults = RunConfig()
    options = [
        click.Option(["--schedule"], help=f"{syntaxes()}."),
        click.Option(
            ["--search"],
            type=click.Choice(list(SEARCHES)),
            help="Design search: "
            + "; ".join(f"{k.title}: {k.summary}" for k in SEARCHES.values())
            + ".",
        ),
    ]
    seen = {"schedule", "search"}
    for kind in [*SCHEDULES.values(), *SEARCHES.values()]:
        for setting in kind.settings:
            if setting.field in seen:
                continue
            seen.add(setting.field)
            kind_type = type(defaults.default_of(setting.field))
            options.append(
                click.Option(
                    [setting.flag, setting.field],
                    type=click.Choice(setting.choices) if setting.choices else kind_type,
                    help=setting.help,
                )
            )
    return options


@main.command(cls=_RunCommand)
@click.option(
    "--task",
    help="Any of EvoGym's 32 task ids, e.g. Walker-v0, Carrier-v0, Climber-v0 (`codesign "
    "doctor` lists them).",
)
@click.option(
    "--task-module",
    help="A module that registers your own tasks (voxelgym.add_task): an importable name or "
    "a path to a .py file; every process of the run imports it.",
)
@click.option("--shape", help="Body grid size HxW (default 5x5, the paper's), e.g. 3x3 or 7x7.")
@click.option(
    "--budget", type=int, help="Distinct bodies to evaluate (initial population included)."
)
@click.option("--population", type=int, help="Bodies per generation.")
@click.option("--seed", type=int, help="Run seed.")
@click.option("--c-star", "c_star", type=float, help="C* of the learning-curve model.")
@click.option(
    "--mi-rule",
    type=click.Choice(MI_RULES),
    help="Which alphas count as MI and how they average (AdaControl's ratio): the paper's, "
    "robust, or learners (only curves that rose; this toolkit's own).",
)
@click.option(
    "--mi-fit",
    type=click.Choice(MI_FITS),
    help="MI estimator: exact least squares (default) or the paper's gradient descent.",
)
@click.option("--mi-gd-steps", type=int, help=f"gd: Adam steps per fit ({RunConfig.mi_gd_steps}).")
@click.option(
    "--mi-gd-lr",
    "mi_gd_learning_rate",
    type=float,
    help=f"gd: Adam step size ({RunConfig.mi_gd_learning_rate:g}).",
)
@click.option(
    "--mi-gd-init-scale",
    type=float,
    help=f"gd: spread of the random start, N(0, s^2) ({RunConfig.mi_gd_init_scale:g}).",
)
@click.option("--survivor-rule", type=click.Choice(["prefix", "evogym"]))
@click.option("--survival-start", type=float, help="GA: survival fraction at the start.")
@click.option("--min-survivors", type=int, help="GA: floor on survivors.")
@click.option("--eval-interval", type=int, help="PPO iterations between curve points.")
@click.option("--checkpoint-every", type=int, help="Commit training at multiples of this.")
@click.option("--config", "config_file", type=click.Path(dir_okay=False), help="TOML settings.")
@click.option(
    "--preset", "preset_name", type=click.Choice(sorted(PRESETS)), help="Settings preset."
)
@click.option("--out", type=click.Path(file_okay=False), help="Run folder (must not exist).")
@_progress_options
def run(config_file, preset_name, out, workers, quiet, log, **options) -> None:
    """Start a co-design run. Settings: the paper's defaults, then --preset, then --config,
    then the options given here."""
    from codesign import run as runner

    workers = _workers(workers)
    try:
        cfg = preset(preset_name) if preset_name else RunConfig()
        if config_file:
            cfg = load_toml(config_file, cfg)
        given = {k: v for k, v in options.items() if v is not None}  # options named as fields
        if "task" in given:
            given["task"] = normalise_task(given["task"])
        check_search_settings(given, given.get("search") or cfg.search)
        if given.get("task_module"):
            from codesign.tasks import resolve

            given["task_module"] = resolve(given["task_module"])
        cfg = RunConfig.from_mapping(given, cfg).validate()
        folder = Path(out or f"runs/{cfg.task}-{cfg.schedule.replace(':', '-')}-seed{cfg.seed}")
        RunStore.check_new(folder)  # before the engine compiles: a bad --out fails at once
    except (ConfigError, StoreError) as exc:
        _fail(exc)
    _prepare_engine(quiet)
    try:
        summary = runner.start(folder, cfg, workers, _reporter(quiet, log))
    except EXPECTED as exc:
        _fail(exc)
    except KeyboardInterrupt:
        _interrupted(folder)
    _done(summary)


def _done(summary) -> None:
    best = (
        f"{summary.best_fitness:.4f} (body {summary.best_body})"
        if math.isfinite(summary.best_fitness)
        else "n/a (no learning-curve point was recorded)"
    )
    click.echo(
        f"done: {summary.evaluations} bodies in {summary.generations} generations, "
        f"{summary.cumulative_iterations} PPO iterations; best fitness {best}.\n"
        f"results: {summary.folder}/run.sqlite  (codesign show {summary.folder})"
    )


@main.command()
@click.argument("folder", type=click.Path(file_okay=False))
@_progress_options
def resume(folder, workers, quiet, log) -> None:
    """Continue a run that stopped or was killed, with its stored settings."""
    from codesign import run as runner

    _check_run_folder(folder)
    _prepare_engine(quiet)
    try:
        summary = runner.resume(folder, _workers(workers), _reporter(quiet, log))
    except EXPECTED as exc:
        _fail(exc)
    except KeyboardInterrupt:
        _interrupted(folder)
    _done(summary)


@main.command()
@click.argument("folder", type=click.Path(file_okay=False))
@click.option(
    "--iterations",
    type=click.IntRange(min=1),
    help="Training budget (default: the run's reevaluate_iterations, 3000 in the paper preset).",
)
@click.option(
    "--top",
    type=click.FloatRange(0, 1, min_open=True),
    default=0.05,
    show_default=True,
    help="Fraction of bodies by final fitness.",
)
@click.option("--all", "all_bodies", is_flag=True, help="Every evaluated body.")
@click.option("--body", "body_ids", type=int, multiple=True, help="A body id (repeatable).")
@_progress_options
def reevaluate(folder, iterations, top, all_bodies, body_ids, workers, quiet, log) -> None:
    """Retrain chosen bodies from scratch with strong control to measure their true potential
    (resumable; stored in the run's database)."""
    from click.core import ParameterSource

    from codesign import run as runner

    top_given = click.get_current_context().get_parameter_source("top") is not (
        ParameterSource.DEFAULT
    )
    chosen = [name for name, given in (("--all", all_bodies), ("--body", body_ids),
              ("--top", top_given)) if given]  # fmt: skip
    if len(chosen) > 1:
        raise click.UsageError(f"give one of --top, --all or --body, not {' and '.join(chosen)}")
    _check_run_folder(folder)
    _prepare_engine(quiet)
    try:
        rows = runner.reevaluate(
            folder,
            iterations,
            None if all_bodies else top,
            list(body_ids),
            _workers(workers),
            _reporter(quiet, log),
        )
    except EXPECTED as exc:
        _fail(exc)
    except KeyboardInterrupt:
        _interrupted(folder)
    within = f" in {iterations} iterations" if iterations else ""
    for r in rows:
        click.echo(  # the true potential is the best return; A is the curve fit's ceiling
            f"body {r['body_id']}: true potential {r['fitness']:.4f} (best return{within}); "
            f"curve fit A {r['potential']:.4g}, alpha "
            f"{r['alpha']:.4g} ({r['status']}{_FIT_NOTE.get(r['status'], '')})"
        )


# what a fit status says about A (learncurve's statuses): only ok / declining identify it
_FIT_NOTE = {"linear": ": curve still rising, A not identified", "saturated": ": flat curve"}


@main.command()
@click.argument("folder", type=click.Path(file_okay=False))
def show(folder) -> None:
    """Summary of a run folder (progress, best body, schedule state), or of a study folder
    (as `codesign study show`)."""
    from rich.console import Console

    from codesign.inspect_run import show as show_run
    from codesign.inspect_run import show_study
    from codesign.study import is_study

    try:
        if is_study(folder):
            show_study(folder, _wide_console())
            return
        with RunStore.open(folder, readonly=True) as store:
            show_run(store, Console())
    except EXPECTED as exc:
        _fail(exc)


@main.command()
@click.argument("folder", type=click.Path(file_okay=False))
@click.option("--format", "fmt", type=click.Choice(["csv"]), default="csv", show_default=True)
@click.option(
    "--table",
    type=click.Choice(EXPORT_TABLES),
    default="bodies",
    show_default=True,
)
@click.option("--out", type=click.Path(dir_okay=False), help="File (default: standard output).")
@click.option("--force", is_flag=True, help="Replace --out if it exists (never a result).")
def export(folder, fmt, table, out, force) -> None:
    """Write one table of a run as CSV (rows in id order: equal runs give equal files)."""
    from codesign.inspect_run import export as export_table
    from codesign.outputs import check_file

    try:
        if out:
            check_file(out, force)
        with RunStore.open(folder, readonly=True) as store:
            text = export_table(store, table)
        if out:
            _write_text(Path(out), text)
    except EXPECTED as exc:
        _fail(exc)
    if not out:
        click.echo(text, nl=False)


@main.command()
@click.argument("folders", nargs=-1, required=True, type=click.Path(file_okay=False))
@click.option(
    "--out",
    type=click.Path(file_okay=False),
    default="report",
    show_default=True,
    help="Folder for report.md and the PNG figures.",
)
@click.option(
    "--mi-rule",
    type=click.Choice(MI_RULES),
    default="robust",
    show_default=True,
    help="How MI statistics fit and average alphas (adacontrol.mi).",
)
@click.option("--force", is_flag=True, help="Write into --out even if it holds files.")
def report(folders, out, mi_rule, force) -> None:
    """The paper's analyses of one or more run or study folders: report.md with PNG figures,
    one part per task. Runs of one schedule and task (several seeds) are aggregated as mean
    and standard deviation."""
    from codesign.outputs import check_folder
    from codesign.report import build

    try:
        for folder in folders:  # what to read first, then where to write
            if not (Path(folder) / "study.json").is_file():
                with RunStore.open(folder, readonly=True):
                    pass
        check_folder(out, force)
        md = build(folders, out, mi_rule=mi_rule)
    except EXPECTED as exc:
        _fail(exc)
    click.echo(f"report: {md}")


@main.command()
@click.argument("folder", type=click.Path(file_okay=False))
@click.option("--body", "body_id", type=int, help="Body id (default with --best).")
@click.option("--best", is_flag=True, help="The best body (true potential when re-evaluated).")
@click.option("--iterations", type=int, help="Use the controller trained to this budget.")
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    default="robot.gif",
    show_default=True,
    help="Animation (.gif, or .mp4 with ffmpeg), or with --bodies a .png.",
)
@click.option(
    "--bodies",
    "top",
    type=click.IntRange(min=1),
    default=None,
    help="Instead: draw the run's N best bodies as coloured voxel grids.",
)
@click.option(
    "--every",
    type=click.IntRange(min=1),
    default=2,
    show_default=True,
    help="Keep every N-th simulation step as a frame.",
)
@click.option("--force", is_flag=True, help="Replace --out if it exists (never a result).")
def render(folder, body_id, best, iterations, out, top, every, force) -> None:
    """Animate a body driven by its stored controller (deterministic policy), or draw the
    run's best bodies."""
    from codesign import render as rd
    from codesign.outputs import check_file

    suffix = Path(out).suffix.lower()
    allowed = (".png",) if top is not None else (".gif", ".mp4")
    if suffix not in allowed:
        _fail(ValueError(f"--out {out}: give a {' or '.join(allowed)} file"))
    if body_id is not None and best:
        raise click.UsageError("give --body ID or --best, not both")
    if top is not None and (body_id is not None or best):
        raise click.UsageError("--bodies N draws the best bodies; it takes no --body or --best")
    try:
        check_file(out, force)
        if top is not None:
            ids = rd.draw_bodies(folder, out, top)
            click.echo(f"bodies {ids}: {out}")
            return
        if body_id is None and not best:
            raise click.UsageError("give --body ID or --best (or --bodies N for a picture)")
        info = rd.animate(folder, body_id, iterations, out, every)
    except EXPECTED as exc:
        _fail(exc)
    except ValueError as exc:  # e.g. .mp4 without ffmpeg
        _fail(exc)
    click.echo(
        f"body {info['body']} ({info['kind']} controller, {info['budget']} iterations): "
        f"return {info['return']:.3f} over {info['steps']} steps -> {out}"
    )


class _StudyGroup(click.Group):
    """``codesign study PLAN.toml ...`` starts a study; ``study resume|show DIR`` act on one."""

    def parse_args(self, ctx, args):
        if args and args[0] not in self.commands and args[0] not in ("--help", "-h"):
            args = ["start", *args]
        return super().parse_args(ctx, args)


@main.group(cls=_StudyGroup)
def study() -> None:
    """A whole experiment grid: every cell of a plan as a run folder under DIR/runs/, all
    runs sharing one pool of workers (this machine, or a Ray cluster).

    \b
    codesign study PLAN.toml --out DIR     start (or --plan paper|reduced)
    codesign study resume DIR              continue after a crash or kill -9
    codesign study show DIR                a table of the runs and the study's progress
    codesign study pack DIR FILE [--slim]  one checked archive, to move or keep (--parts)
    codesign study unpack FILE DIR         back into a folder, on any machine
    """


def _backend_options(f):
    f = click.option(
        "--segment-cache/--no-segment-cache",
        default=True,
        show_default=True,
        help="Read back member-segments another run of the study already trained (DIR/cache/; "
        "same results, less training).",
    )(f)
    f = click.option(
        "--in-flight",
        type=click.IntRange(min=1),
        default=None,
        help="Runs open at once (default: twice the workers, at least 2).",
    )(f)
    f = click.option(
        "--address",
        default=None,
        help="Ray: HOST:PORT of an existing cluster's head (default: a local Ray instance).",
    )(f)
    f = click.option(
        "--backend",
        type=click.Choice(["local", "ray"]),
        default="local",
        show_default=True,
        help="local: worker processes on this machine; ray: Ray tasks (pip install "
        '"codesign[ray]").',
    )(f)
    return _progress_options(f)


def _study_plan(plan_file, plan_name):
    from codesign import plan as plans

    if plan_file and plan_name:
        raise click.UsageError("give a PLAN file or --plan NAME, not both")
    if not plan_file and not plan_name:
        raise click.UsageError("give a PLAN file or --plan paper|reduced")
    return plans.load(plan_file) if plan_file else plans.builtin(plan_name)


@study.command("start", hidden=True)
@click.argument("plan_file", required=False, type=click.Path(dir_okay=False))
@click.option("--plan", "plan_name", help="A built-in plan: paper, reduced or paper-scale.")
@click.option("--out", type=click.Path(file_okay=False), help="Study folder (must not exist).")
@click.option(
    "--write-plan",
    type=click.Path(dir_okay=False),
    help="Write the plan as TOML to this file (to edit) and stop.",
)
@click.option("--force", is_flag=True, help="With --write-plan: replace the file if it exists.")
@click.option("--dry-run", is_flag=True, help="Print the runs and the work they need; run none.")
@_backend_options
def study_start(plan_file, plan_name, out, write_plan, force, dry_run, backend, address,
                in_flight, segment_cache, workers, quiet, log) -> None:  # fmt: skip
    """Start a study from a plan."""
    from codesign import plan as plans
    from codesign import study as studies

    try:
        plan = _study_plan(plan_file, plan_name)
        if write_plan:
            from codesign.outputs import check_file

            check_file(write_plan, force)
            _write_text(Path(write_plan), plans.to_toml(plan))
            click.echo(f"plan {plan.name}: {len(plan.cells())} runs -> {write_plan}")
            return
        if dry_run:
            _prepare_engine(quiet)
            _print_estimate(plan, workers, quiet)
            return
        if not out:
            raise click.UsageError("give --out DIR (the study folder)")
        studies.check_new(out)  # before a pool starts: nothing is written for a bad --out
        pool = _pool(backend, workers, address)
    except EXPECTED as exc:
        _fail(exc)
    with pool:
        studies.create(out, plan)
        _run_study(out, pool, in_flight, segment_cache, quiet, log)


def _pool(backend, workers, address):
    from codesign.pool import make_pool

    return make_pool(backend, workers, address)


def _print_estimate(plan, workers, quiet) -> float:
    """The runs, their body-iterations and the core-hours they need on this machine."""
    from codesign.estimate import plan_cost
    from codesign.study_progress import count, hours

    cost = plan_cost(plan, on_measure=lambda t: click.echo(
        f"measuring this machine's training speed on {t} (the first time also compiles the "
        "engine, about two minutes)...", err=True))  # fmt: skip
    n = workers or os.cpu_count() or 1
    if not quiet:
        click.echo(f"{'run':<50} {'PPO body-iterations':>22}  core-hours")
        for run in cost.runs:
            amount = f"{run.high:,}" if run.exact else f"{run.low:,}-{run.high:,}"
            click.echo(f"  {run.name:<48} {amount:>22}  {run.core_seconds / 3600:8.2f}")
    click.echo(
        f"{cost.plan_name}: {len(cost.runs)} runs, {cost.low:,.0f}-{cost.high:,.0f} PPO "
        f"body-iterations (adaptive schedules between their bounds); at most "
        f"{cost.core_seconds / 3600:,.1f} core-hours, {hours(cost.core_seconds / n)} on "
        f"{count(n, 'worker')}. Speed here: {cost.speed_text()}."
    )
    return cost.core_seconds


def _run_study(folder, pool, in_flight, segment_cache, quiet, log, only=()) -> None:
    from codesign import study as studies
    from codesign.study_progress import study_reporter

    _prepare_engine(quiet)
    plan = studies.load(folder)
    _print_estimate(plan, pool.workers, quiet=True)
    reporter = study_reporter("quiet" if quiet else log)
    try:
        summary = studies.execute(folder, pool, reporter, in_flight, segment_cache, only)
    except EXPECTED as exc:
        _fail(exc)
    except KeyboardInterrupt:
        click.echo(
            f"\ninterrupted: everything committed is kept; continue with `codesign study "
            f"resume {folder}`",
            err=True,
        )
        os._exit(130)  # run threads and workers end with the process
    done = sum(s.finished for s in summary.runs)
    click.echo(
        f"study {folder}: {done}/{len(summary.runs)} runs finished"
        + (f", {len(summary.failures)} failed" if summary.failures else "")
        + f" (codesign study show {folder}; codesign report {folder})"
    )
    if summary.cache is not None and summary.cache.hits + summary.cache.misses:
        cache = summary.cache
        share = cache.iterations_served / (cache.iterations_served + cache.iterations_trained)
        click.echo(
            f"segment cache: {cache.hits:,} member-segments read back, {cache.misses:,} trained; "
            f"{cache.iterations_served:,} body-iterations not trained again ({share:.0%})"
        )
    for name, message in summary.failures.items():
        click.echo(f"  {name}: {message}", err=True)
    if summary.failures:
        sys.exit(1)


@study.command("resume")
@click.argument("folder", type=click.Path(file_okay=False))
@click.option(
    "--only",
    multiple=True,
    metavar="PATTERN",
    help="Work on these runs only (a shell glob on run names, repeatable); the others are "
    "left as they are. Example: --only 'BridgeWalker-v0-*'.",
)
@_backend_options
def study_resume(folder, only, backend, address, in_flight, segment_cache, workers, quiet,
                 log) -> None:  # fmt: skip
    """Continue a study (after a crash, Ctrl-C or kill -9) with its stored plan; any backend
    and any number of workers give the same results."""
    from codesign import study as studies

    try:
        studies.selected(studies.load(folder), only)
        studies.check_writable(folder)  # before a pool starts
        pool = _pool(backend, workers, address)
    except EXPECTED as exc:
        _fail(exc)
    with pool:
        _run_study(folder, pool, in_flight, segment_cache, quiet, log, only)


@study.command("show")
@click.argument("folder", type=click.Path(file_okay=False))
def study_show(folder) -> None:
    """A table of the study's runs (state, bodies, PPO iterations, best fitness) and its
    total progress."""
    from codesign.inspect_run import show_study

    try:
        show_study(folder, _wide_console())
    except EXPECTED as exc:
        _fail(exc)


@study.command("pack")
@click.argument("folder", type=click.Path(file_okay=False))
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--slim", is_flag=True, help="Keep only the controllers that resuming reads.")
@click.option("--force", is_flag=True, help="Replace FILE if it is an earlier pack.")
@click.option(
    "--parts",
    is_flag=True,
    help="Keep each finished run in a pack of its own beside FILE (FILE's stem.RUN."
    "pack), rewritten only when it changes; unpack reads them from beside FILE.",
)
def study_pack(folder, file, slim, force, parts) -> None:
    """Write a study (or a run folder) as one checked archive FILE that `study unpack` turns
    back into a folder on any machine; the same folder gives the same bytes. It can be packed
    while it runs."""
    from codesign import pack as packs

    try:
        summary = packs.pack(folder, file, slim=slim, force=force, parts=parts)
    except (*EXPECTED, OSError) as exc:
        _fail(exc)
    left = f", {summary.controllers_left_out} left out (slim)" if summary.slim else ""
    if parts:
        left += f"; {summary.parts} finished runs in parts beside it"
    click.echo(
        f"packed {summary.kind} {folder}: {summary.files} files, "
        f"{summary.size / 1e6:.1f} MB -> {Path(file).stat().st_size / 1e6:.1f} MB; "
        f"{summary.controllers_kept} controllers kept{left} -> {file}"
    )


@study.command("unpack")
@click.argument("file", type=click.Path(dir_okay=False))
@click.argument("folder", type=click.Path(file_okay=False))
def study_unpack(file, folder) -> None:
    """Check a pack against its manifest and write it as FOLDER (new or empty), ready for
    `study show`, `study resume`, `report` and `export` (or `resume` for a run)."""
    from codesign import pack as packs

    try:
        summary, manifest = packs.unpack(file, folder)
    except (*EXPECTED, OSError) as exc:
        _fail(exc)
    made = f"packed by codesign {manifest.get('packages', {}).get('codesign', '?')}"
    if summary.commit:
        made += f" at {summary.commit}"
    again = "codesign study resume" if summary.kind == "study" else "codesign resume"
    parts = f" and {summary.parts} parts" if summary.parts else ""
    click.echo(
        f"unpacked {summary.kind} -> {folder}: {summary.files} files{parts} checked "
        f"({'slim' if summary.slim else 'full'}, {made}); continue with `{again} {folder}`"
    )


@main.command()
def doctor() -> None:
    """What this installation has: package versions, the engine's compiled-code cache, the
    measured training speeds, threads, and whether the optional Ray backend is installed."""
    import importlib.metadata as md
    import importlib.util

    from codesign import engine
    from codesign import throughput as tp

    dists = ["codesign", "voxelsim", "voxelgym", "ppo-lite", "learncurve", "adacontrol",
             "morph-evolve", "morph-vae", "morph-laser", "numba", "torch", "numpy",
             "ray"]  # fmt: skip
    for name in dists:
        try:
            version = md.version(name)
        except md.PackageNotFoundError:
            version = "not installed" + (" (optional: pip install \"codesign[ray]\")"
                                         if name == "ray" else "")  # fmt: skip
        click.echo(f"{name:<14} {version}")
    kernels = engine.cached_kernels()
    state = f"{kernels} compiled kernels" if kernels else "empty: the first run compiles (~1 min)"
    click.echo(f"engine cache   {engine.cache_dir()} ({state})")
    speeds = tp.cache_path()
    import voxelgym

    known = [t for t in voxelgym.TASKS if tp.known(t)]
    click.echo(
        f"speed cache    {speeds} ({', '.join(known) if known else 'nothing measured yet'})"
    )
    click.echo(f"cores          {os.cpu_count()} (workers default to all of them)")
    families: dict[str, list[str]] = {}
    for spec in voxelgym.TASKS.values():
        families.setdefault(spec.family, []).append(spec.id)
    click.echo(f"tasks          {len(voxelgym.TASKS)} (voxelgym's registry):")
    for family, ids in families.items():
        click.echo(f"  {family:<12} {', '.join(ids)}")
    if importlib.util.find_spec("ray") is None:
        click.echo("ray backend    unavailable (codesign study --backend ray needs the extra)")
