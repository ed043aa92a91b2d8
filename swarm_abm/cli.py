"""The ``swarm-abm`` command line.

Every subcommand turns bad input into one line on stderr naming what is wrong
and what is allowed, and exits with status 2, before any simulation starts.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from swarm_abm import __version__
from swarm_abm.console import COMPILING, NoticeIfSlow, Progress
from swarm_abm.errors import SwarmConfigError
from swarm_abm.outputs import check_output_file, make_output_dir
from swarm_abm.parameters import PARAMETERS, Parameter, axes, fresh_seed, run_config, values_of

EPILOG_RUN = """\
examples:
  swarm-abm run                                  the basic study configuration
  swarm-abm run --robots 40 --cluster-size 5 --boxes 20 --seed 7
  swarm-abm run --arena random --out runs/random.parquet
  swarm-abm run --arena my_arena.toml --agent-every 10 --out runs/tracks.csv
  swarm-abm run --walk levy:alpha=1.2 --seed 3
  swarm-abm run --join formula                   the paper's join probability P2

Defaults are the study's basic configuration: side layout (4 x 4 m) with the
arena file's 10 boxes, 30 robots, cluster size 3, the study's controller (join
rule 'always'), 3000 ticks (300 s). A flag given overrides the arena or
controller file; a flag not given leaves the file's value. The seed is printed
and saved with every output, so any run can be repeated exactly.
"""


class _OneLineParser(argparse.ArgumentParser):
    """Argument errors as one line (``swarm-abm: error: ...``) and exit 2, no usage block."""

    def error(self, message: str):
        """Print the problem and where to read more, then exit with status 2."""
        self.exit(2, f"swarm-abm: error: {message} (see '{self.prog} --help')\n")


def _whole_at_least(minimum: int):
    """An argparse type: a whole number >= ``minimum``, parsed as a run parameter's flag is."""
    return Parameter("value", int, "", minimum=minimum).parse


_non_negative = _whole_at_least(0)
_positive = _whole_at_least(1)


def _whole_in(minimum: int, maximum: int, meaning: str = ""):
    """An argparse type: a whole number from ``minimum`` to ``maximum`` (``meaning`` says more)."""
    allowed = f"a whole number from {minimum} to {maximum}{meaning}"

    def parse(text: str) -> int:
        try:
            if minimum <= (value := int(text)) <= maximum:
                return value
        except ValueError:
            pass
        raise argparse.ArgumentTypeError(f"expected {allowed}, got {text!r}")

    return parse


#: Flags other than the run parameters that several commands have; each command adds its help.
_FLAGS: dict[str, dict] = {
    "--seed": {"type": _non_negative},
    "--seeds": {"type": _positive, "metavar": "K"},
    "--root-seed": {"type": _non_negative, "metavar": "S"},
    "--jobs": {"type": _positive, "metavar": "N"},
    "--out": {"type": Path, "metavar": "FILE"},
    "--store": {"type": Path, "metavar": "DIR"},
    "--scheduler": {"metavar": "ADDRESS"},
    "--force": {"action": "store_true"},
    "--quiet": {"action": "store_true"},
}


def _flag(p: argparse.ArgumentParser, name: str, text: str, **kwargs) -> None:
    """Add flag ``name`` with help ``text``: its ``_FLAGS`` spec with ``kwargs`` over it."""
    p.add_argument(name, help=text, **{**_FLAGS.get(name, {}), **kwargs})


def _out_dir(p: argparse.ArgumentParser, default: str, what: str, flag: str = "--out-dir") -> None:
    """Add the flag of the folder where ``what`` (the outputs) go: ./``default`` if not given."""
    text = f"where {what} go (default: ./{default})"
    p.add_argument(flag, type=Path, default=Path(default), metavar="DIR", help=text)


def _run_flags(p: argparse.ArgumentParser, names, *, many: bool = False, default=None,
               helps: dict | None = None, required=()) -> None:  # fmt: skip
    """A flag per run parameter of ``names``, as swarm_abm.parameters declares it.

    None when not given (:func:`swarm_abm.parameters.resolve` fills it in). ``many``: it
    takes several values; ``default``: the default in words of all; ``helps``: a
    command's own help of some; ``required``: those that must be given.
    """
    for name in names:
        param = PARAMETERS[name]
        text = (helps or {}).get(name, param.help)
        if name not in required:  # a flag that must be given has no default to tell
            text += f" (default: {default or param.describe_default()})"
        p.add_argument(param.flag, type=None if param.choices else param.parse,
                       choices=param.choices, nargs="+" if many else None, default=None,
                       metavar=param.metavar, required=name in required, help=text)  # fmt: skip


def _command(sub, name: str, runs=(), **texts) -> argparse.ArgumentParser:
    """A subcommand whose texts print as written; ``runs``: the flags of one run and ``--seed``."""
    p = sub.add_parser(name, formatter_class=argparse.RawDescriptionHelpFormatter, **texts)
    if runs:
        _run_flags(p, runs)
        _flag(p, "--seed", "seed of the run (default: a fresh one, printed)")
    return p


def _note(text: str) -> None:
    """Say ``text`` on stderr at once: what a command does, a warning, an error."""
    print(text, file=sys.stderr, flush=True)


def _add_picture_parsers(sub) -> None:
    """The ``viz``, ``animate`` and ``nfa`` subcommands."""
    viz = _command(
        sub, "viz", axes(), help="watch a run in the browser (a Mesa app served by solara)",
        description="Serve the browser app on HOST:PORT: the arena to scale with robots "
                    "coloured by state, live plots of E(t) and of the robots per state, the "
                    "goodness so far; step, play and reset it, change the run's parameters. "
                    "The flags set the parameters the app starts with. Needs the viz extra: "
                    "pip install 'swarm-abm[viz]'.",
        epilog="example:\n  swarm-abm viz --join always --robots 40 --seed 7\n"
               "then open the printed address (default http://127.0.0.1:8765).",
    )  # fmt: skip
    viz.add_argument("--host", default="127.0.0.1", help="address to listen on "
                     "(default: 127.0.0.1, this machine only)")  # fmt: skip
    viz.add_argument("--port", type=_whole_in(0, 65535, " (0: any free port)"), default=8765,
                     help="port to listen on; 0 picks a free one (default: 8765)")  # fmt: skip

    anim = _command(
        sub, "animate", axes(), help="record a run as an animated GIF or MP4",
        description="Run one simulation and draw every K-th tick (the app's picture, with the "
                    "tick, landmarks explored and goodness so far) into a GIF (Pillow) or an "
                    "MP4 (needs the video extra: pip install 'swarm-abm[video]'). Frames are "
                    "written as they are drawn, so memory stays flat however long the run.",
        epilog="examples:\n  swarm-abm animate --ticks 3000 --every 10 --out run.gif\n"
               "  swarm-abm animate --join always --seed 7 --every 20 --out run.mp4",
    )  # fmt: skip
    anim.add_argument("--every", type=_positive, default=10, metavar="K",
                      help="draw every K-th tick (default: 10)")  # fmt: skip
    _flag(anim, "--out", "the animation: FILE.gif or FILE.mp4", required=True)
    anim.add_argument("--fps", type=_positive, default=20, metavar="N",
                      help="frames per second of the animation (default: 20)")  # fmt: skip
    _flag(anim, "--size", "frame height in pixels (default: 480; the legend adds width)",
          type=_whole_at_least(160), default=480, metavar="PIXELS")  # fmt: skip
    _flag(anim, "--ranges", "also draw each robot's proximity and range-and-bearing ranges",
          action="store_true")  # fmt: skip
    _flag(anim, "--quiet", "no progress bar")

    nfa = _command(
        sub, "nfa", help="draw the controller's state machine (PNG or SVG)",
        description="Draw the state machine the robots execute, from the controller's own "
                    "graph: every state in its LED colour, every transition labelled with its "
                    "rule (P1 to P4, t1, t2 and the conditions).",
        epilog="examples:\n  swarm-abm nfa --out nfa.svg\n"
               "  swarm-abm nfa --controller my_controller.toml --join always --out nfa.png",
    )  # fmt: skip
    _flag(nfa, "--out", "the diagram: FILE.png or FILE.svg", required=True)
    helps = {
        "controller": "controller file (TOML) whose state machine to draw",
        "join": "join rule to draw",
        "cluster_size": "cluster size N to draw",
    }
    _run_flags(nfa, helps, helps=helps)


EPILOG_SWEEP = """\
examples:
  swarm-abm sweep                                the study's grid: 27 configurations x 10 seeds
  swarm-abm sweep --robots 20 40 --boxes 0 --seeds 5
  swarm-abm sweep --experiment random_layouts    a shipped experiment (also: arena_6x6, noise)
  swarm-abm sweep --experiment my_grid.toml --store runs/my_grid
  swarm-abm sweep --walk ballistic levy:alpha=1.2 --cluster-size 3
  swarm-abm sweep --scheduler tcp://10.0.0.5:8786   on a Dask cluster

A flag given replaces that axis of the experiment (the study's by default); every
other axis keeps the experiment's values. Walks are paired: every walk of a grid
cell runs on the cell's seeds. Each run is written to the store as it finishes: run
the same command again after Ctrl-C or a crash and only the missing runs run (also
those of a part file that cannot be read any more).

The store remembers its grid (DIR/_experiment.json). Without --store, the experiment's
own grid goes to results/NAME and any other grid (flags that change an axis or the
root seed) to results/NAME-HASH, named after the grid; more --seeds extend a store.
A --store holding another grid is refused. Read the store with
swarm_abm.read_results(DIR) or 'swarm-abm report DIR'; 'swarm-abm store check DIR'
lists what is wrong in it.
"""


def _add_sweep_parsers(sub) -> None:
    """The ``sweep`` subcommand."""
    sweep = _command(
        sub,
        "sweep",
        help="run a grid of configurations into a durable results store",
        description="Run every configuration of a grid with paired seeds from one root, on "
        "all local cores or a Dask cluster, writing each run to a Parquet results "
        "store as it finishes (resumable). With no grid: the study's 27 "
        "configurations (robots 20/30/40 x cluster size 1/3/5 x boxes 0/10/20, side "
        "layout, 3000 ticks) with 10 seeds each.",
        epilog=EPILOG_SWEEP,
    )
    sweep.add_argument("--experiment", metavar="NAME|FILE", help="experiment file (TOML: grid, "
                       "fixed parameters, seeds, root seed) or a shipped one: study (the "
                       "default), random_layouts, arena_6x6, noise")  # fmt: skip
    _run_flags(sweep, axes(), many=True, default="the experiment's")
    _flag(sweep, "--seeds", "runs per configuration (default: the experiment's, 10)")
    _flag(sweep, "--root-seed", "root of every seed (default: the experiment's, 1)")
    _add_store_arguments(sweep, default_store="results/EXPERIMENT_NAME, or "
                         "results/EXPERIMENT_NAME-HASH for a grid the flags changed; a store "
                         "of another grid is refused")  # fmt: skip
    _flag(sweep, "--jobs", "local worker processes (default: all cores)")
    sweep.add_argument("--batch", type=_positive, metavar="N", help="runs per Dask task "
                       "(default: about 4 tasks per worker thread, at most 16 runs)")  # fmt: skip
    _flag(sweep, "--quiet", "no progress bar")


def _add_report_parser(sub) -> None:
    """The ``report`` subcommand."""
    report = _command(
        sub,
        "report",
        help="the study's results table and figures from a results store",
        description="Read a results store (or a .parquet / .csv results file) and print "
        "the study's results table as Markdown: per configuration (robots, cluster size, "
        "boxes, and any other parameter that varies) the runs, the four worst-case "
        "exploration times, the worst-case goodness and the mean goodness with its 95% "
        "bootstrap interval. Writes it as results.md and results.csv with the figures "
        "(PNG and SVG): E(t) per configuration comparing swarm sizes (mean and worst "
        "case), goodness bars per cluster size, and a goodness heatmap over robots x "
        "boxes per cluster size.",
        epilog="examples:\n  swarm-abm report results/study\n"
        "  swarm-abm report results/walks --by walk --out-dir report-walks",
    )
    report.add_argument(
        "results", type=Path, metavar="RESULTS", help="results store folder or file"
    )
    report.add_argument(
        "--by",
        metavar="AXIS",
        help="group by this column too and compare its values in the figures, e.g. walk "
        "(default: the figures compare swarm sizes)",
    )
    _out_dir(report, "report", "results.md, results.csv and the figures")


def _cmd_report(args: argparse.Namespace) -> int:
    from swarm_abm.report import make_report
    from swarm_abm.store import read_results

    frame = read_results(args.results)
    if args.out_dir.resolve() == args.results.resolve():
        raise SwarmConfigError(
            "the report would go inside the results store",
            key="--out-dir",
            value=str(args.out_dir),
            allowed="another folder",
        )
    report = make_report(frame, args.out_dir, by=args.by, source=str(args.results))
    print(report.markdown)
    failed = f"; {report.failed} failed runs left out" if report.failed else ""
    print(
        f"\n{int(report.table['runs'].sum())} runs in {len(report.table)} configurations"
        f"{failed}; worst case: for each rank the latest time over the runs (ticks; "
        f"the horizon means never explored)"
    )
    print(f"wrote {', '.join(p.name for p in report.files)} in {args.out_dir}")
    return 0


def _add_store_parser(sub) -> None:
    """The ``store`` subcommand (``store check``)."""
    store = _command(
        sub,
        "store",
        help="check a results store: unreadable parts, foreign files, misplaced runs",
        description="Look after a results store folder.",
    )
    actions = store.add_subparsers(dest="action", metavar="ACTION", required=True)
    check = _command(
        actions,
        "check",
        help="list what is wrong in a store; --fix moves bad files aside",
        description="List the problems of a results store: part files that cannot be read "
        "(their runs are missing; a sweep runs them again), files that are not the store's "
        "(swarm-abm ignores them, pandas.read_parquet(DIR) fails on them), an unreadable "
        "manifest, runs stored more than once, runs that are not of the grid the manifest "
        "names (a report would count them). Exit status 1 if there is any. --fix moves "
        "the bad files into DIR/_quarantine/ (read by neither swarm-abm nor pandas; "
        "nothing is deleted) and compacts the store; runs of another grid stay.",
        epilog="examples:\n  swarm-abm store check results/study\n"
        "  swarm-abm store check results/study --fix",
    )
    check.add_argument("store", type=Path, metavar="DIR", help="results store folder")
    check.add_argument(
        "--fix",
        action="store_true",
        help="move the bad files into DIR/_quarantine/ and compact the store",
    )


def _cmd_store(args: argparse.Namespace) -> int:
    from swarm_abm.experiment import describe_grid
    from swarm_abm.store import QUARANTINE, check_store

    found = check_store(args.store)
    grid = found.manifest
    if grid is not None:
        axes = describe_grid(grid["values"])
        what = (f"the store of {grid.get('experiment', '?')} ({axes}; root seed "
                f"{grid['root_seed']}, {grid.get('seeds', '?')} seeds)")  # fmt: skip
    else:
        what = "a store without a manifest (the next sweep of its grid writes one)"
    failed = f", {found.failed} of them failed" if found.failed else ""
    print(f"{found.path}: {what}: {_count(found.runs, 'run')}{failed} in "
          f"{_count(found.parts, 'part file')}")  # fmt: skip
    problems = found.problems()
    for line in problems:
        print(f"problem: {line}")
    if not problems:
        print("no problems")
        return 0
    if not args.fix:
        fix = f"swarm-abm store check {found.path} --fix"
        print(f"{_count(len(problems), 'problem')}; '{fix}' moves the bad files into "
              f"{found.path / QUARANTINE} and compacts the store")  # fmt: skip
        return 1
    for source, target in found.fix():
        print(f"moved {source} to {target}")
    print(f"fixed; the store now has {_count(len(check_store(found.path).problems()), 'problem')}")
    return 0


def _add_store_arguments(p: argparse.ArgumentParser, default_store: str) -> None:
    """The flags of commands that write runs to a results store (sweep, compare)."""
    kept = f"finished runs in it are not run again (default: {default_store})"
    _flag(p, "--store", f"results store folder; {kept}")
    _flag(p, "--force", "run again the runs already finished in the store")
    dask = "(needs pip install 'swarm-abm[dask]'; swarm-abm installed on the workers)"
    _flag(p, "--scheduler", f"run on this Dask scheduler instead of local processes {dask}")


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "es" if noun.endswith("s") else "s")


def _cmd_sweep(args: argparse.Namespace) -> int:
    import dataclasses

    from swarm_abm.experiment import PARAMETERS, load_experiment
    from swarm_abm.store import grid_of
    from swarm_abm.sweep import (
        SweepInterrupted,
        check_layouts,
        pending_jobs,
        run_sweep,
        sweep_store,
    )

    if args.scheduler is not None and args.jobs is not None:
        raise SwarmConfigError(
            "--jobs is for local processes; a Dask cluster has its own workers",
            key="--jobs",
            value=args.jobs,
            allowed="--jobs or --scheduler, not both",
        )
    base = load_experiment(args.experiment or "study")
    given = {"seeds": args.seeds, "root_seed": args.root_seed}
    given = {k: v for k, v in given.items() if v is not None}
    experiment = dataclasses.replace(base.with_values(**values_of(args, PARAMETERS)), **given)
    jobs = experiment.jobs()
    check_layouts(jobs)  # before a store is made for them
    adhoc = grid_of(experiment.manifest()) != grid_of(base.manifest())
    store, which = sweep_store(experiment, args.store, adhoc=adhoc)
    _note(f"swarm-abm sweep: {which}")
    where = (
        f"the Dask cluster at {args.scheduler}"
        if args.scheduler is not None
        else _count(min(args.jobs or os.cpu_count() or 1, len(jobs)), "local process")
    )
    _note(
        f"swarm-abm sweep: {experiment.name} ({experiment.describe()}): "
        f"{_count(len(experiment.cells()), 'configuration')} x "
        f"{_count(len(experiment.walks()), 'walk')} x "
        f"{experiment.seeds} seeds = {len(jobs)} runs, root seed {experiment.root_seed}, "
        f"on {where}"
    )
    todo = len(pending_jobs(jobs, store, args.force))
    if todo < len(jobs) or store.unreadable:  # after a warning: how many run again
        _note(f"swarm-abm sweep: {len(jobs) - todo} runs already in the store, {todo} to run")
    try:
        outcome = run_sweep(jobs, store, root_seed=experiment.root_seed, force=args.force,
                            processes=args.jobs, scheduler=args.scheduler, batch=args.batch,
                            progress=not args.quiet)  # fmt: skip
    except SweepInterrupted as stop:
        outcome = stop.partial
    print(outcome.summary())
    print(
        f"results in {store.path} (swarm_abm.read_results('{store.path}'); "
        f"swarm-abm report {store.path})"
    )
    return 130 if outcome.interrupted else 1 if outcome.failed else 0


EPILOG_TUNE = """\
examples:
  swarm-abm tune --budget 2000                   the study's controller on the side arena
  swarm-abm tune --param p_return=1e-4:1e-2:log biased_ticks=10:1000 --budget 500
  swarm-abm tune --arena side random --seeds 10 --test-arena cardinal
  swarm-abm tune --param p_return_rule=constant,time returning.tangential_avoidance.gain=1:10
  swarm-abm tune --objective coverage --out tune-coverage
  swarm-abm tune --experiment my_tuning.toml     [tune], [fixed] and [grid] in one file

Parameters: every number of the state machine (swarm-abm schema controller,
'parameters') and every behaviour parameter as STATE.BEHAVIOUR.PARAM. Without
--param or a [tune.params] table: the study's P1 shift and patience, P3, the P4
constants lambda and kappa, and the reconnaissance and biased exploration times.
Instances are the grid's cells (--arena, --robots, ...) x --seeds seeds. Each trial
races one configuration over the instances; Optuna's WilcoxonPruner stops it once it
is significantly worse than the best. Runs go to OUT/store as they finish and the
tuner's state to OUT/tune.journal: the same command again resumes, and a larger
--budget extends. OUT gets best.toml (swarm-abm run --controller OUT/best.toml),
report.md, trials.csv, importances.csv, test.csv and convergence.png.
"""


#: The run parameters whose values make a tuning's instances (``tune``'s flags).
TUNE_AXES = ("arena", "robots", "cluster_size", "boxes", "ticks", "noise")


def _add_tune_parser(sub) -> None:
    """The ``tune`` subcommand."""
    tune = _command(
        sub,
        "tune",
        help="tune the controller's numbers by racing (Optuna), with a held-out test",
        description="Tune numeric parameters of the controller over ranges, spending at "
        "most --budget simulation runs: Optuna's TPE sampler proposes configurations and "
        "each races over the instances (arena layouts x seeds), stopped early by a paired "
        "Wilcoxon test against the best so far. Then the best runs against the starting "
        "controller on fresh seeds (a held-out test). Needs pip install 'swarm-abm[tune]'.",
        epilog=EPILOG_TUNE,
    )
    tune.add_argument(
        "--param",
        nargs="+",
        metavar="NAME=RANGE",
        help="tuned parameters: NAME=LOW:HIGH, NAME=LOW:HIGH:log, or NAME=A,B,... for "
        "categorical values; whole-number parameters get whole numbers (default: the "
        "file's [tune.params], else the study's space)",
    )
    tune.add_argument(
        "--experiment",
        metavar="FILE",
        help="a TOML file: [tune] (params, budget, objective, direction, seed, test_arena, "
        "test_seeds) beside [fixed] and [grid] (the instances), seeds, root_seed",
    )
    tune.add_argument("--budget", type=_positive, metavar="N", help="simulation runs the "
                      "tuning may spend, at least one race (default: 1000)")  # fmt: skip
    _out_dir(tune, "tune-results", "the results", flag="--out")
    _flag(tune, "--store", "results store of the runs (default: OUT/store)")
    tune.add_argument("--objective", metavar="COLUMN", help="a metric column of the results "
                      "store, averaged over the instances (default: goodness)")  # fmt: skip
    tune.add_argument("--minimize", action="store_const", const="minimize", dest="direction",
                      default=None, help="minimise the objective (default: maximise)")  # fmt: skip
    _run_flags(tune, TUNE_AXES, many=True, default="the file's, else the study's",
               helps={"arena": "arenas (landmark layouts) of the instances"})  # fmt: skip
    tune.add_argument("--controller", nargs=1, metavar="FILE", help="the controller tuned; "
                      "its values are the start (default: the study's)")  # fmt: skip
    _flag(tune, "--seeds", "instance seeds per cell (default: the file's, else 10)")
    _flag(tune, "--root-seed", "root of the instance seeds (default: the file's, else 1)")
    _flag(tune, "--seed", "seed of the sampler and of each trial's order of instances "
          "(default: 1)", metavar="S")  # fmt: skip
    tune.add_argument("--test-arena", nargs="+", metavar="NAME|FILE",
                      help="more arenas for the held-out test (it always runs the tuning "
                      "arenas on fresh seeds)")  # fmt: skip
    tune.add_argument("--test-seeds", type=_positive, metavar="K",
                      help="held-out seeds per test arena (default: 30)")  # fmt: skip
    _flag(tune, "--jobs", "local worker processes (default: all cores)")
    _flag(tune, "--scheduler", "run on this Dask scheduler instead of local processes")
    _flag(tune, "--quiet", "no progress display")


def _cmd_tune(args: argparse.Namespace) -> int:
    try:
        import optuna  # noqa: F401
    except ImportError:
        raise SwarmConfigError(
            "tuning needs Optuna, not installed here",
            key="tune",
            allowed="install it with: pip install 'swarm-abm[tune]'",
        ) from None
    from swarm_abm.sweep import RunsFailedError, SweepInterrupted
    from swarm_abm.tune import tune

    axes = {n: getattr(args, n) for n in (*TUNE_AXES, "controller")}
    try:
        result = tune(
            args.param, out=args.out, store=args.store, experiment=args.experiment,
            budget=args.budget, objective=args.objective, direction=args.direction,
            seed=args.seed, seeds=args.seeds, root_seed=args.root_seed,
            test_arena=args.test_arena, test_seeds=args.test_seeds, jobs=args.jobs,
            scheduler=args.scheduler, progress=not args.quiet, **axes,
        )  # fmt: skip
    except RunsFailedError as err:
        _note(f"swarm-abm: error: {err}")
        return 1
    except SweepInterrupted as stop:  # in a race, or in the held-out test
        _note(f"swarm-abm: interrupted after {stop.partial.runs_spent} runs: the same command "
              "resumes")  # fmt: skip
        return 130
    print(f"swarm-abm {__version__} tune  {result.spec.describe()}  budget "
          f"{result.spec.budget}  seed {result.spec.seed}")  # fmt: skip
    print(result.text())
    print(f"wall time {result.wall_seconds:.0f} s ({result.runs_simulated} runs simulated now)")
    print(f"wrote {', '.join(p.name for p in result.files)} in {args.out}")
    return 0


def _build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(
        prog="swarm-abm",
        description="Agent-based simulator of foot-bot swarms that explore landmarks by "
                    "probabilistic clustering and return home by phototaxis.",
    )  # fmt: skip
    parser.add_argument("--version", action="version", version=f"swarm-abm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_OneLineParser)

    run = _command(sub, "run", PARAMETERS, help="run one simulation and print its results",
                   description="Run one simulation; print the landmarks' exploration "
                               "times, the goodness and the wall time.",
                   epilog=EPILOG_RUN)  # fmt: skip
    _flag(
        run,
        "--out",
        "write the collected data to FILE (.parquet or .csv) and the run record (seed, "
        "parameters, metrics) to FILE.json; with --agent-every the agent data goes to FILE "
        "with '.agents' before the suffix",
    )
    run.add_argument(
        "--tick",
        choices=("auto", "compiled", "python"),
        default="auto",
        help="how the behaviours' forces are computed; every choice gives the same results "
        "for a seed, and every phase of a tick is compiled. auto (default): compiled for "
        "every behaviour that has a compiled form, a plugin's forces called back in Python; "
        "compiled: refuse a run with a behaviour that has none; python: every behaviour's "
        "Python forces (to check a compiled form against its Python one)",
    )
    _flag(run, "--quiet", "no progress bar")

    from swarm_abm.bench import SCENARIOS

    bench = sub.add_parser("bench", help="time the standard scenarios",
                           description="Time standard scenarios, each in a fresh process "
                                       "after a warm-up, and print ticks per second, "
                                       "milliseconds per tick and peak memory.")  # fmt: skip
    only = f"run only these scenarios ({', '.join(s.name for s in SCENARIOS)})"
    bench.add_argument("--only", nargs="+", metavar="NAME", help=only)
    repeats = ", ".join(f"{s.repeats} for {s.name}" for s in SCENARIOS)
    _flag(
        bench, "--repeats", f"runs per scenario (default: {repeats})", type=_positive, metavar="N"
    )
    bench.add_argument("--json", type=Path, metavar="FILE", help="also write the results as JSON")
    bench.add_argument(
        "--compare", type=Path, metavar="REF",
        help="an earlier bench JSON (another commit, another machine): print the speed-up of "
        "each scenario, also divided by the two machines' reference-workload times",
    )  # fmt: skip

    sub.add_parser(
        "arenas", help="list the built-in arenas", description="List the built-in arena files."
    )

    compare = _command(
        sub, "compare", help="compare exploration walks on paired seeds",
        description=(
            "Run every walk on the same seeds (hence the same arenas, boxes and start\n"
            "poses) over a grid of configurations, on all cores. Prints per walk the mean\n"
            "and median goodness with 95% bootstrap intervals, the mean exploration time\n"
            "of each landmark, the landmarks never explored and the coverage, and a paired\n"
            "Wilcoxon signed-rank test for each pair of walks (Holm-adjusted); writes the\n"
            "per-run results and a figure of mean E(t) per walk."
        ),
        epilog="example:\n  swarm-abm compare --walk levy ballistic\n"
               "  swarm-abm compare --walk ballistic levy:alpha=1.2 brownian --robots 20 40 "
               "--seeds 10",
    )  # fmt: skip
    _run_flags(compare, ("walk", "arena", "robots", "cluster_size", "boxes"), many=True,
               helps={"walk": "two or more walks (see 'swarm-abm plugins')"},
               required=("walk",))  # fmt: skip
    _flag(compare, "--seeds", "paired seeds per grid cell (default: 20)", default=20, metavar="N")
    _flag(compare, "--root-seed", "root of all seeds (default: a fresh one, printed and saved)")
    _run_flags(compare, ("ticks", "join", "noise"))
    _run_flags(compare, ("controller",), helps={"controller": "controller file whose walk is "
                                                              "replaced"})  # fmt: skip
    _flag(compare, "--jobs", "worker processes (default: all cores)")
    _out_dir(
        compare, "compare-results", "results.csv, summary.csv, tests.csv, et.png and compare.json"
    )
    compare.add_argument(
        "--format",
        choices=("csv", "parquet"),
        default="csv",
        help="per-run results file format (default: csv)",
    )
    _add_store_arguments(compare, default_store="OUT_DIR/runs")

    validate = _command(
        sub, "validate", help="compare the model with runs of a reference simulator",
        description=(
            "Run every configuration found in a reference CSV (columns robots,\n"
            "cluster_size, obstacles, layout, seed, t1..tM: one row per run of the\n"
            "reference simulator, exploration times in ticks) with the model, on all\n"
            "cores, and print per configuration the mean goodness and mean sorted\n"
            "exploration times of both, the difference of the mean goodness with a 95%\n"
            "bootstrap interval and a two-sided Mann-Whitney U test; configurations whose\n"
            "test rejects at --alpha are flagged. By default each model run starts from\n"
            "the layout (boxes and robots) that ARGoS placed for a reference run's seed,\n"
            "so the two samples are paired on layouts (--layouts). A last line gives the\n"
            "noise floor: the mean |difference| and the time agreement that a model\n"
            "matching the reference exactly would show with these sample sizes\n"
            "(resampled from the pooled runs). With --states it also prints where the\n"
            "time goes (share of robot-time per state, transitions per run), how many\n"
            "configurations' shares agree within 0.01, and the give-up rate per exploring\n"
            "tick of both with binomial 95% intervals.\n"
            "Writes validation.csv, model_runs.csv and validation.png (and states.csv with\n"
            "--states) to --out-dir."
        ),
        epilog="examples:\n"
               "  swarm-abm validate --reference argos_runs.csv\n"
               "  swarm-abm validate --reference argos_runs.csv --seeds 30 "
               "--states argos_states.csv\n\n"
               "The package ships the study's calibration runs (30 robots, side layout, ARGoS):\n"
               "  swarm-abm validate --reference study",
    )  # fmt: skip
    validate.add_argument(
        "--reference",
        required=True,
        metavar="FILE|study|study-unseeded",
        help="reference CSV, or the shipped ARGoS runs of the study's controller: 'study' "
        "(20 runs per configuration, each with its own controller random stream: independent "
        "samples) or 'study-unseeded' (10 per configuration made as the study made its own: "
        "every run draws the same controller stream, only the layout differs)",
    )
    validate.add_argument(
        "--states",
        metavar="FILE|study|study-unseeded",
        help="optional per-run state shares and transition counts of the "
        "reference ('study', 'study-unseeded': the shipped file of that name)",
    )
    _flag(
        validate, "--seeds", "model runs per configuration (default: as many as the reference has)"
    )
    _flag(
        validate,
        "--root-seed",
        "root of the model's seeds (default: 1, so the table is reproducible)",
        default=1,
    )
    validate.add_argument(
        "--alpha", type=float, default=0.01, help="level of the Mann-Whitney test (default: 0.01)"
    )
    validate.add_argument(
        "--layouts",
        choices=("reference", "model"),
        default="reference",
        help="'reference' (default): model run r of a configuration starts from the boxes "
        "and robots that ARGoS placed for the seed of reference run r mod n (its "
        "<distribute> placement, reproduced), so both samples share their layouts; "
        "'model': every layout is drawn from the model run's own seed",
    )
    _run_flags(validate, ("ticks", "join", "controller", "walk", "noise"),
               helps={"noise": PARAMETERS["noise"].help + "; a reference file's columns "
                      "named as noise settings (proximity.noise_level) give each "
                      "configuration's"})  # fmt: skip
    _run_flags(validate, ("arena",), default="the reference's layout column",
               helps={"arena": "arena for every configuration instead of the reference's "
                               "layout (e.g. a variant of the basic arena)"})  # fmt: skip
    _flag(validate, "--jobs", "worker processes (default: all cores)")
    _out_dir(validate, "validation", "the tables and the figure")

    _add_picture_parsers(sub)
    _add_sweep_parsers(sub)
    _add_report_parser(sub)
    _add_store_parser(sub)
    _add_tune_parser(sub)

    schema = sub.add_parser(
        "schema",
        help="print the JSON Schema of arena, controller or experiment files",
        description="Print the JSON Schema (draft 2020-12) of a file format, so editors can "
        "complete and check the files: e.g. with the Even Better TOML extension, put "
        "'#:schema ./arena.schema.json' on the first line of an arena file. The controller "
        "schema lists every installed behaviour with its parameters and ranges, the experiment "
        "schema every run parameter with its unit, range and default.",
    )
    schema.add_argument("kind", choices=("arena", "controller", "experiment"),
                        help="which file format: arena, controller or experiment")  # fmt: skip
    _flag(schema, "--out", "write the schema to FILE instead of printing it")

    sub.add_parser(
        "plugins",
        help="list every behaviour and where it comes from",
        description="List the registered behaviours: name, kind, parameters with "
        "defaults and allowed ranges, and the package or module that "
        "provides each; plugins that failed to load are reported.",
    )
    return parser


def _write_frame(frame, path: Path) -> None:
    if path.suffix == ".parquet":
        frame.to_parquet(path)
    else:
        frame.to_csv(path)


def _cmd_run(args: argparse.Namespace) -> int:
    import time

    from swarm_abm.model import warm_up
    from swarm_abm.runner import record

    if args.out is not None:
        check_output_file(args.out, (".parquet", ".csv"), "results table")
    seed = args.seed if args.seed is not None else fresh_seed()
    # the record states what ran: the controller's and the arena's values spelled out
    config = run_config(**values_of(args))
    compiled = {"compiled": True, "python": False}.get(args.tick)
    with NoticeIfSlow(COMPILING, quiet=args.quiet):
        try:
            model = config.build(seed, compiled=compiled)
        except SwarmConfigError as e:
            if e.key != "compiled":
                raise
            raise SwarmConfigError("this run has a behaviour without a compiled form (a "
                                   "plugin)", key="--tick", value="compiled",
                                   allowed="auto (its forces are called back in Python) or "
                                   "python") from None  # fmt: skip
        # so that the wall time below is the run's own
        compile_seconds = warm_up(model.compiled, walk=config.walk, controller=config.controller)
    progress = Progress(config.ticks, "tick", enabled=not args.quiet)
    start = time.perf_counter()
    interrupted = False
    try:
        model.run(lambda tick: progress.update())
    except KeyboardInterrupt:
        interrupted = True
    finally:
        progress.close()
    rec = record(model, config, time.perf_counter() - start)
    if interrupted:
        _note(f"swarm-abm: interrupted at tick {model.steps} of {config.ticks} (seed {seed}); "
              f"goodness {rec.goodness:.3f} over the {rec.ticks_run} ticks run, "
              f"{sum(rec.explored)} of {len(rec.explored)} landmarks explored")  # fmt: skip
        if args.out is not None:
            _save_run(model, rec, args.out)
        return 130
    names = model.layout.landmarks
    print(f"swarm-abm {__version__}  arena={model.layout.spec.name}  robots={config.robots}  "
          f"cluster size={model.params.cluster_size}  boxes={model.layout.n_boxes}  "
          f"ticks={config.ticks}  join={model.params.join}  seed={seed}")  # fmt: skip
    if config.argos_seed is not None:
        print(f"layout     ARGoS's placement for its seed {config.argos_seed}")
    if config.walk:
        print(f"walk       {config.walk}")
    if config.noise:
        print(f"noise      {config.noise}")
    print("landmark   position          explored at")
    for i, (t, done) in enumerate(zip(rec.exploration_times, rec.explored, strict=True)):
        x, y = names[i]
        when = f"tick {t}" if done else f"never (T = {config.ticks})"
        print(f"  {i + 1:<8} ({x:+.2f}, {y:+.2f})    {when}")
    print(f"goodness   {rec.goodness:.3f}")
    print(f"coverage   {rec.coverage:.3f} of the free floor")
    which = "compiled" if model.compiled else "forces in Python"
    print(f"wall time  {rec.wall_seconds:.2f} s ({config.ticks / rec.wall_seconds:.0f} ticks/s, "
          f"{which})")  # fmt: skip
    if compile_seconds > 2.0:
        print(
            f"           (plus {compile_seconds:.0f} s compiling the kernels once after this "
            "install; they are cached on disk now)"
        )
    return _save_run(model, rec, args.out) if args.out is not None else 0


def _save_run(model, rec, out: Path) -> int:
    """Write the run's data and record; if ``out`` fails, save them in the temp folder."""
    import tempfile

    from swarm_abm.datacollection import tick_table

    frame = tick_table(model)
    frame["seed"] = rec.seed
    frames = [(out, frame)]
    if rec.config.agent_every:
        agents = model.datacollector.get_agent_vars_dataframe()
        agents["seed"] = rec.seed
        frames.append((out.with_name(out.stem + ".agents" + out.suffix), agents))
    record_text = json.dumps(rec.to_json(), indent=2)
    try:
        written = _write_all(frames, out, record_text)
    except OSError as err:
        rescue = Path(tempfile.gettempdir()) / f"swarm-abm-run-{rec.seed}{out.suffix}"
        written = _write_all([(rescue.with_name(p.name.replace(out.stem, rescue.stem, 1)), f)
                              for p, f in frames], rescue, record_text)  # fmt: skip
        _note(
            f"swarm-abm: error: could not write {out}: {err.strerror or err}; saved the run "
            f"to {', '.join(str(p) for p in written)} instead"
        )
        return 1
    print("wrote      " + ", ".join(str(p) for p in written))
    return 0


def _write_all(frames, out: Path, record_text: str) -> list[Path]:
    for path, frame in frames:
        _write_frame(frame, path)
    meta = out.with_name(out.name + ".json")
    meta.write_text(record_text)
    return [p for p, _ in frames] + [meta]


def _cmd_bench(args: argparse.Namespace) -> int:
    from swarm_abm import bench

    known = {s.name: s for s in bench.SCENARIOS}
    chosen = args.only or list(known)
    for name in chosen:
        if name not in known:
            raise SwarmConfigError("unknown benchmark scenario", key="--only", value=name,
                                   allowed=", ".join(known))  # fmt: skip
    if args.json is not None and not args.json.parent.exists():
        raise SwarmConfigError(
            "the output folder does not exist",
            key="--json",
            value=str(args.json.parent),
            allowed="an existing folder",
        )
    reference = bench.read_results(args.compare) if args.compare is not None else None
    machine = bench.machine_speed()
    rows = []
    for name in chosen:
        _note(f"running {name}: {known[name].note} ...")
        rows.append(bench.run_scenario(known[name], args.repeats))
    print(bench.format_table(rows))
    print(f"machine speed: reference workload {machine['reference_ms']:.1f} ms "
          f"(spread {machine['spread_ms']:.1f} ms); lower is a faster machine")  # fmt: skip
    if reference is not None:
        print(f"\ncompared with {args.compare}:")
        print(bench.format_comparison(rows, machine, reference))
    if args.json is not None:
        args.json.write_text(json.dumps({"version": __version__, "machine": machine,
                                         "scenarios": rows}, indent=2))  # fmt: skip
    return 0


def _cmd_arenas(args: argparse.Namespace) -> int:
    from swarm_abm.arena import list_builtin_arenas

    arenas = list_builtin_arenas()
    width = max(len(n) for n in arenas)
    for name, description in arenas.items():
        print(f"{name:<{width}}  {description}")
    return 0


def _cmd_plugins(args: argparse.Namespace) -> int:
    import warnings

    from swarm_abm import registry

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", registry.PluginWarning)
        specs = registry.available()
        failures = registry.REGISTRY.failures
    for spec in specs:
        print(f"{spec.name}  [{spec.kind}]  from {spec.origin} ({spec.via})")
        if spec.summary:
            print(f"    {spec.summary}")
        for key, p in spec.params.items():
            doc = f"  {p.doc}" if p.doc else ""
            print(f"    {key} = {p.default:g}  in {p.allowed()}{doc}")
    for message in failures:
        _note(f"swarm-abm: warning: {message}")
    for name, origins in registry.REGISTRY.conflicts().items():
        _note(f"swarm-abm: warning: behaviour {name!r} is claimed by several packages "
              f"({', '.join(origins)}) and cannot be used; uninstall all but one")  # fmt: skip
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    if args.kind == "arena":
        from swarm_abm.arena.fileformat import arena_json_schema as make
    elif args.kind == "experiment":
        from swarm_abm.experiment import experiment_json_schema as make
    else:
        from swarm_abm.composition import controller_json_schema as make
    text = json.dumps(make(), indent=2, ensure_ascii=False) + "\n"
    if args.out is None:
        sys.stdout.write(text)
        return 0
    check_output_file(args.out, (".json",), "JSON Schema")
    args.out.write_text(text, encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    import math

    from swarm_abm import comparison as cmp
    from swarm_abm.sweep import check_compare_store

    cmp.check_walks(args.walk, args.controller)
    store = args.store or args.out_dir / "runs"
    check_compare_store(store)  # before the line saying what runs (compare checks it too)
    make_output_dir(args.out_dir)
    grid = {k: v for k, v in values_of(args, ("arena", "robots", "cluster_size", "boxes")).items()
            if v is not None}  # fmt: skip
    n_cells = math.prod(len(v) for v in grid.values())
    runs = len(args.walk) * n_cells * args.seeds
    root = args.root_seed if args.root_seed is not None else fresh_seed()
    _note(
        f"swarm-abm compare: {len(args.walk)} walks x {n_cells} cell(s) x {args.seeds} seeds "
        f"= {runs} runs, root seed {root}, store {store}"
    )
    from swarm_abm.sweep import RunsFailedError, SweepInterrupted

    try:
        result = cmp.compare(
            args.walk, **grid, seeds=args.seeds, root_seed=root, ticks=args.ticks,
            join=args.join, controller=args.controller, noise=args.noise, store=store,
            force=args.force, jobs=args.jobs, scheduler=args.scheduler,
        )  # fmt: skip
    except (RunsFailedError, SweepInterrupted) as err:
        result = err.partial
    written = result.write(args.out_dir, args.format)
    results_path = args.out_dir / f"results.{args.format}"
    if not result.complete:
        result.outcome.resumable = args.root_seed is not None  # else: the same flags draw anew
        _note(f"swarm-abm: error: {result.outcome.summary()}; the finished runs are in "
              f"{results_path} and {store} (--root-seed {root} resumes)")  # fmt: skip
        return 130 if result.outcome.interrupted and not result.outcome.failed else 1
    settings = result.settings
    print(f"swarm-abm {__version__} compare  root seed {root}  ticks {settings['ticks']}  "
          f"join {settings['join']}  noise {settings['noise'] or 'none'}")  # fmt: skip
    print(result.text())
    print(f"\nwrote {', '.join(p.name for p in written)} in {args.out_dir}; runs in {store}")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from swarm_abm.sweep import SweepInterrupted
    from swarm_abm.validation import validate

    make_output_dir(args.out_dir)

    def say(reference, jobs, unplaced) -> None:
        for line in unplaced:
            _note(f"swarm-abm: warning: {line}")
        _note(f"swarm-abm validate: {len(reference.configurations())} configurations, "
              f"{len(reference.frame)} reference runs, {len(jobs)} model runs, "
              f"root seed {args.root_seed}")  # fmt: skip

    try:
        found = validate(args.reference, states=args.states, seeds=args.seeds,
                         root_seed=args.root_seed, alpha=args.alpha, layouts=args.layouts,
                         processes=args.jobs, on_start=say,
                         **values_of(args, ("ticks", "join", "controller", "walk", "noise",
                                            "arena")))  # fmt: skip
    except SweepInterrupted as stop:
        found = stop.partial
    written = found.write(args.out_dir)
    if not found.result.complete:
        _note(f"swarm-abm: error: {found.result.summary(found.settings['runs'])}; the finished "
              f"runs are in {args.out_dir / 'model_runs.csv'}")  # fmt: skip
        return 130 if found.result.interrupted else 1
    print(
        f"swarm-abm {__version__} validate  reference {found.reference.path}  root seed "
        f"{args.root_seed}  ticks {found.settings['ticks']}"
    )
    print(found.text())
    print(f"wrote {', '.join(written)} in {args.out_dir}")
    return 0


def _cmd_animate(args: argparse.Namespace) -> int:
    import time

    from swarm_abm.animate import animate, check_out, n_frames
    from swarm_abm.drawing import make_model

    check_out(args.out)
    seed = args.seed if args.seed is not None else fresh_seed()
    model = make_model(seed=seed, **values_of(args, axes()))
    ticks = model.horizon
    total = n_frames(ticks, args.every)
    print(
        f"swarm-abm {__version__} animate  arena={model.layout.spec.name}  "
        f"robots={model.n_robots}  cluster size={model.params.cluster_size}  "
        f"boxes={model.layout.n_boxes}  ticks={ticks}  join={model.params.join}  "
        f"seed={seed}  every={args.every}  frames={total}",
        flush=True,
    )
    progress = Progress(ticks, "tick", "animating", enabled=not args.quiet)
    start = time.perf_counter()
    try:
        frames = animate(model, args.out, every=args.every, fps=args.fps, height_px=args.size,
                         ranges=args.ranges,
                         progress=lambda tick: progress.update())  # fmt: skip
    except KeyboardInterrupt:
        _note(f"swarm-abm: interrupted at tick {model.steps} of {ticks}; the frames so far are "
              f"in {args.out}")  # fmt: skip
        return 130
    finally:
        progress.close()
    print(
        f"explored   {model.n_explored} of {model.n_landmarks} landmarks, goodness "
        f"{model.goodness:.3f}"
    )
    print(
        f"wrote      {args.out} ({frames} frames, {args.out.stat().st_size / 1e6:.1f} MB) "
        f"in {time.perf_counter() - start:.1f} s"
    )
    return 0


def _cmd_nfa(args: argparse.Namespace) -> int:
    from swarm_abm.composition import load_composition
    from swarm_abm.nfa import check_out, draw_state_machine

    check_out(args.out)
    # the controller's graph as a run would build it, without a model (no swarm to size)
    composition = load_composition(args.controller)
    # None: the controller file's own join rule and cluster size (the study's by default)
    p = composition.controller_params(join=args.join, cluster_size=args.cluster_size)
    graph = composition.state_machine(p)
    name = args.controller or "the study's controller"
    title = (
        f"{name}: join = {p.join}, N = {p.cluster_size}  "
        "(state colour = the robots' LED; rules tried in the order listed)"
    )
    draw_state_machine(graph, args.out, title=title)
    print(
        f"wrote {args.out}: {graph.number_of_nodes()} states, {graph.number_of_edges()} transitions"
    )
    return 0


def _cmd_viz(args: argparse.Namespace) -> int:
    import importlib.util

    missing = [m for m in ("solara", "altair") if importlib.util.find_spec(m) is None]
    if missing:
        raise SwarmConfigError(
            f"the browser app needs {' and '.join(missing)}, not installed here", key="viz",
            allowed="install them with: pip install 'swarm-abm[viz]'",
        )  # fmt: skip
    from swarm_abm.drawing import CONTROLS_ENV

    # the app starts from the run that 'run' would make of these flags (the files' values
    # spelled out); bad input fails here, in one line, before the server starts
    config = run_config(**values_of(args, axes()))
    controls = {**values_of(config, axes()), "seed": args.seed if args.seed is not None
                else fresh_seed()}  # fmt: skip
    config.build(controls["seed"])  # its walk, and a layout that can be placed
    import socket

    try:  # a busy port or an address not of this machine: one line now, not a traceback later
        with socket.socket() as s:
            s.bind((args.host, args.port))
            port = s.getsockname()[1]
    except OSError as err:
        raise SwarmConfigError(f"cannot listen there ({err.strerror or err})", key="--port",
                               value=f"{args.host}:{args.port}",
                               allowed="a free port on an address of this machine, or "
                                       "--port 0 for any free port") from None  # fmt: skip
    os.environ[CONTROLS_ENV] = json.dumps(controls)
    print(f"swarm-abm {__version__} viz: serving on http://{args.host}:{port}  "
          f"(seed {controls['seed']}; Ctrl-C stops it)", flush=True)  # fmt: skip
    import warnings

    # Mesa's ComponentsView trips solara's hook linter, and solara warns about cookies
    # over plain http on localhost: neither is the user's to act on.
    warnings.filterwarnings("ignore", category=UserWarning, module="solara.validate_hooks")
    warnings.filterwarnings("ignore", category=UserWarning, module="solara.server.starlette")
    from solara.__main__ import cli as solara_cli

    # in this process: the simulator's modules are loaded already, the server starts sooner
    solara_cli(["run", "swarm_abm.app:page", "--host", args.host, "--port", str(port),
                "--production", "--no-open", "--no-check-version", "--log-level", "warning"],
               prog_name="solara", standalone_mode=False)  # fmt: skip
    return 0


COMMANDS = {"run": _cmd_run, "validate": _cmd_validate, "bench": _cmd_bench,
            "arenas": _cmd_arenas, "compare": _cmd_compare, "plugins": _cmd_plugins,
            "viz": _cmd_viz, "animate": _cmd_animate, "nfa": _cmd_nfa,
            "schema": _cmd_schema, "sweep": _cmd_sweep, "report": _cmd_report,
            "store": _cmd_store, "tune": _cmd_tune}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``swarm-abm`` command."""
    import warnings

    def one_line(message, category, filename, lineno, file=None, line=None):
        _note(f"swarm-abm: warning: {message}")

    warnings.showwarning = one_line
    parser = _build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        code = COMMANDS[args.command](args)
        sys.stdout.flush()  # a reader that closed the pipe is found here, not at exit
        return code
    except SwarmConfigError as err:
        for problem in err.problems:  # a file with several mistakes: one line each
            _note(f"swarm-abm: error: {problem}")
        return 2
    except KeyboardInterrupt:
        _note("swarm-abm: interrupted")
        return 130
    except BrokenPipeError:  # `swarm-abm plugins | head -1`: the reader has what it wanted
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no error at exit
        return 1
    except OSError as err:  # an output path that cannot be written (or an input not read)
        if err.filename is None:
            raise
        _note(f"swarm-abm: error: {err.filename}: {err.strerror or err}")
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
