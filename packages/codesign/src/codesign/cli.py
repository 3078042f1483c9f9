"""The ``codesign`` command: run, resume, reevaluate, show and export co-design studies."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import click

from codesign.config import PRESETS, ConfigError, RunConfig, load_toml, normalise_task, preset
from codesign.store import RunStore, StoreError
from codesign.workers import WorkerError

EXPECTED = (ConfigError, StoreError, WorkerError)

# option name -> RunConfig field, for the options that map one to one
RUN_OPTIONS = {
    "task": "task",
    "schedule": "schedule",
    "budget": "budget",
    "population": "population",
    "seed": "seed",
    "L": "L",
    "U": "U",
    "I": "I",
    "r_thr": "r_thr",
    "c_star": "c_star",
    "survivor_rule": "survivor_rule",
    "fit_increment": "fit_increment",
    "fit_min": "fit_min",
    "fit_max": "fit_max",
    "eval_interval": "eval_interval",
    "checkpoint_every": "checkpoint_every",
}


def _workers(value: int | None) -> int:
    return int(value) if value else (os.cpu_count() or 1)


def _reporter(quiet: bool, log: str):
    from codesign.progress import reporter

    return reporter("quiet" if quiet else log)


def _fail(exc: Exception):
    raise click.ClickException(str(exc)) from None


def _interrupted(folder) -> None:
    click.echo(
        f"\ninterrupted: everything committed is kept; continue with `codesign resume {folder}`",
        err=True,
    )
    sys.exit(130)


@click.group()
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


@main.command()
@click.option("--task", help="EvoGym task: Walker-v0, Carrier-v0, Pusher-v0, BridgeWalker-v0.")
@click.option("--schedule", help="adacontrol, fixed:<C> or fitcontrol:<delta>.")
@click.option(
    "--budget", type=int, help="Distinct bodies to evaluate (initial population included)."
)
@click.option("--population", type=int, help="Bodies per generation.")
@click.option("--seed", type=int, help="Run seed.")
@click.option("--L", "L", type=int, help="AdaControl: lower training budget.")
@click.option("--U", "U", type=int, help="AdaControl: upper training budget.")
@click.option("--I", "I", type=int, help="AdaControl: iterations per pseudo step.")
@click.option("--r-thr", "r_thr", type=float, help="AdaControl: MI-ratio threshold.")
@click.option("--c-star", "c_star", type=float, help="C* of the learning-curve model.")
@click.option("--survivor-rule", type=click.Choice(["prefix", "evogym"]))
@click.option("--fit-increment", type=int, help="FitControl: iterations per increment.")
@click.option("--fit-min", type=int, help="FitControl: first budget.")
@click.option("--fit-max", type=int, help="FitControl: largest budget.")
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
        given = {RUN_OPTIONS[k]: v for k, v in options.items() if v is not None}
        if "task" in given:
            given["task"] = normalise_task(given["task"])
        cfg = RunConfig.from_mapping(given, cfg).validate()
    except ConfigError as exc:
        _fail(exc)
    folder = Path(out or f"runs/{cfg.task}-{cfg.schedule.replace(':', '-')}-seed{cfg.seed}")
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
    from codesign import run as runner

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
    for r in rows:
        click.echo(
            f"body {r['body_id']}: fitness {r['fitness']:.4f}, true potential A "
            f"{r['potential']:.4f}, alpha {r['alpha']:.4g} ({r['status']})"
        )


@main.command()
@click.argument("folder", type=click.Path(file_okay=False))
def show(folder) -> None:
    """Summary of a run folder: progress, best body, schedule state."""
    from rich.console import Console

    from codesign.inspect_run import show as show_run

    try:
        with RunStore.open(folder) as store:
            show_run(store, Console())
    except EXPECTED as exc:
        _fail(exc)


@main.command()
@click.argument("folder", type=click.Path(file_okay=False))
@click.option("--format", "fmt", type=click.Choice(["csv"]), default="csv", show_default=True)
@click.option(
    "--table",
    type=click.Choice(["bodies", "curves", "steps", "generations"]),
    default="bodies",
    show_default=True,
)
@click.option("--out", type=click.Path(dir_okay=False), help="File (default: standard output).")
def export(folder, fmt, table, out) -> None:
    """Write one table of a run as CSV (rows in id order: equal runs give equal files)."""
    from codesign.inspect_run import export as export_table

    try:
        with RunStore.open(folder) as store:
            text = export_table(store, table)
    except EXPECTED as exc:
        _fail(exc)
    if out:
        Path(out).write_text(text)
    else:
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
def report(folders, out) -> None:
    """The paper's analyses of one or more run folders: report.md with PNG figures. Runs of
    one schedule and task (several seeds) are aggregated as mean and standard deviation."""
    from codesign.report import build

    try:
        md = build(folders, out)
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
def render(folder, body_id, best, iterations, out, top, every) -> None:
    """Animate a body driven by its stored controller (deterministic policy), or draw the
    run's best bodies."""
    from codesign import render as rd

    try:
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
