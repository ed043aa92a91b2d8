"""The ``swarm-abm`` command line.

Every subcommand turns bad input into one line on stderr naming what is wrong
and what is allowed, and exits with status 2, before any simulation starts.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from swarm_abm import __version__
from swarm_abm.errors import SwarmConfigError

EPILOG_RUN = """\
examples:
  swarm-abm run                                  the basic study configuration
  swarm-abm run --robots 40 --cluster-size 5 --boxes 20 --seed 7
  swarm-abm run --arena random --join always --out runs/random.parquet
  swarm-abm run --arena my_arena.toml --agent-every 10 --out runs/tracks.csv

Defaults are the centre of the study's grid: side layout (4 x 4 m), 30 robots,
cluster size 3, 10 boxes, 3000 ticks (300 s). The seed is printed and saved
with every output, so any run can be repeated exactly.
"""


def _non_negative(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def _add_run_arguments(p: argparse.ArgumentParser) -> None:
    from swarm_abm.controller import JOIN_RULES

    p.add_argument("--arena", default="side", metavar="NAME|FILE",
                   help="built-in arena name (see 'swarm-abm arenas') or path to an arena "
                        "TOML file (default: side, the study's basic arena)")
    p.add_argument("--robots", type=_positive, default=30, metavar="N",
                   help="swarm size (default: 30)")
    p.add_argument("--cluster-size", type=_positive, default=3, metavar="N",
                   help="robots needed to explore a landmark (default: 3)")
    p.add_argument("--boxes", type=_non_negative, default=10, metavar="N",
                   help="random 0.2 x 0.2 m boxes (default: 10)")
    p.add_argument("--ticks", type=_positive, default=3000, metavar="T",
                   help="horizon in ticks of 0.1 s (default: 3000)")
    p.add_argument("--join", choices=JOIN_RULES, default="formula",
                   help="join rule: 'formula' (P2 of the SPEC, default) or 'always' "
                        "(the study's own code: join at once, fixed 0.30 m)")  # fmt: skip


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="swarm-abm",
        description="Agent-based simulator of foot-bot swarms that explore landmarks by "
                    "probabilistic clustering and return home by phototaxis.",
    )  # fmt: skip
    parser.add_argument("--version", action="version", version=f"swarm-abm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = sub.add_parser("run", help="run one simulation and print its results",
                         description="Run one simulation; print the landmarks' exploration "
                                     "times, the goodness and the wall time.",
                         epilog=EPILOG_RUN,
                         formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    _add_run_arguments(run)
    run.add_argument("--seed", type=_non_negative, default=None,
                     help="seed of the run (default: a fresh one, printed)")
    run.add_argument("--agent-every", type=_non_negative, default=0, metavar="K",
                     help="also collect state, x, y, heading of every agent every K ticks "
                          "(default: 0, off)")
    run.add_argument("--out", type=Path, default=None, metavar="FILE",
                     help="write the collected data to FILE (.parquet or .csv) and the run "
                          "record (seed, parameters, metrics) to FILE.json; with "
                          "--agent-every the agent data goes to FILE with '.agents' before "
                          "the suffix")
    run.add_argument("--quiet", action="store_true", help="no progress bar")

    bench = sub.add_parser("bench", help="time the standard scenarios",
                           description="Time standard scenarios, each in a fresh process "
                                       "after a warm-up, and print ticks per second, "
                                       "milliseconds per tick and peak memory.")  # fmt: skip
    bench.add_argument("--only", nargs="+", metavar="NAME", default=None,
                       help="run only these scenarios (study-heaviest, swarm-200, swarm-1000)")
    bench.add_argument("--repeats", type=_positive, default=None, metavar="N",
                       help="runs per scenario (default: 5, 2 and 1)")
    bench.add_argument("--json", type=Path, default=None, metavar="FILE",
                       help="also write the results as JSON")

    sub.add_parser("arenas", help="list the built-in arenas",
                   description="List the built-in arena files.")
    return parser


def _progress(total: int, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=total, unit="tick", desc="simulating", leave=False, file=sys.stderr)
    return bar, lambda tick: bar.update(1)


def _check_out(out: Path | None) -> None:
    if out is None:
        return
    if out.suffix not in (".parquet", ".csv"):
        raise SwarmConfigError("unsupported output format", key="--out", value=str(out),
                               allowed="a file name ending in .parquet or .csv")  # fmt: skip
    if not out.parent.exists():
        raise SwarmConfigError("the output folder does not exist", key="--out",
                               value=str(out.parent), allowed="an existing folder")  # fmt: skip


def _write_frame(frame, path: Path) -> None:
    if path.suffix == ".parquet":
        frame.to_parquet(path)
    else:
        frame.to_csv(path)


def _cmd_run(args: argparse.Namespace) -> int:
    import numpy as np

    from swarm_abm.runner import RunConfig, record

    _check_out(args.out)
    seed = args.seed if args.seed is not None else int(np.random.SeedSequence().entropy % 2**32)
    config = RunConfig(arena=str(args.arena), robots=args.robots, cluster_size=args.cluster_size,
                       boxes=args.boxes, ticks=args.ticks, join=args.join,
                       agent_every=args.agent_every)  # fmt: skip
    model = config.build(seed)
    bar, progress = _progress(config.ticks, args.quiet)
    import time

    start = time.perf_counter()
    try:
        model.run(progress)
    finally:
        if bar is not None:
            bar.close()
    rec = record(model, config, time.perf_counter() - start)
    names = model.layout.landmarks
    print(f"swarm-abm {__version__}  arena={model.layout.spec.name}  robots={config.robots}  "
          f"cluster size={config.cluster_size}  boxes={model.layout.n_boxes}  "
          f"ticks={config.ticks}  join={config.join}  seed={seed}")  # fmt: skip
    print("landmark   position          explored at")
    for i, (t, done) in enumerate(zip(rec.exploration_times, rec.explored, strict=True)):
        x, y = names[i]
        when = f"tick {t}" if done else f"never (T = {config.ticks})"
        print(f"  {i + 1:<8} ({x:+.2f}, {y:+.2f})    {when}")
    print(f"goodness   {rec.goodness:.3f}")
    print(f"coverage   {rec.coverage:.3f} of the free floor")
    print(f"wall time  {rec.wall_seconds:.2f} s ({config.ticks / rec.wall_seconds:.0f} ticks/s)")
    if args.out is not None:
        frame = model.datacollector.get_model_vars_dataframe()
        frame.index.name = "tick"
        frame["seed"] = seed
        _write_frame(frame, args.out)
        written = [args.out]
        if config.agent_every:
            agents = model.datacollector.get_agent_vars_dataframe()
            agents["seed"] = seed
            path = args.out.with_name(args.out.stem + ".agents" + args.out.suffix)
            _write_frame(agents, path)
            written.append(path)
        meta = args.out.with_name(args.out.name + ".json")
        meta.write_text(json.dumps(rec.to_json(), indent=2))
        written.append(meta)
        print("wrote      " + ", ".join(str(p) for p in written))
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from swarm_abm.bench import SCENARIOS, format_table, run_scenario

    known = {s.name: s for s in SCENARIOS}
    chosen = args.only or list(known)
    for name in chosen:
        if name not in known:
            raise SwarmConfigError("unknown benchmark scenario", key="--only", value=name,
                                   allowed=", ".join(known))  # fmt: skip
    if args.json is not None and not args.json.parent.exists():
        raise SwarmConfigError("the output folder does not exist", key="--json",
                               value=str(args.json.parent), allowed="an existing folder")
    rows = []
    for name in chosen:
        print(f"running {name}: {known[name].note} ...", file=sys.stderr, flush=True)
        rows.append(run_scenario(known[name], args.repeats))
    print(format_table(rows))
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


def _cmd_arenas(args: argparse.Namespace) -> int:
    from swarm_abm.arena import list_builtin_arenas

    arenas = list_builtin_arenas()
    width = max(len(n) for n in arenas)
    for name, description in arenas.items():
        print(f"{name:<{width}}  {description}")
    return 0


COMMANDS = {"run": _cmd_run, "bench": _cmd_bench, "arenas": _cmd_arenas}


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``swarm-abm`` command."""
    parser = _build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return COMMANDS[args.command](args)
    except SwarmConfigError as err:
        print(f"swarm-abm: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("swarm-abm: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
