"""SMAC3's algorithm configuration facade on swarm-abm tune's problem (docs/tune.md).

The measurement behind the choice of Optuna: the same instances, space, budget (in
simulation runs) and held-out test as ``swarm-abm tune``, with SMAC3 2.x proposing
and racing the configurations (its intensifier races challengers against the
incumbent over instances). Run it in a venv with ``pip install smac`` and swarm-abm::

    python docs/tune_compare_smac.py --seeds 10 --budget 2000 --workers 2 --out smac

It prints the incumbent, the held-out test (the same fresh seeds as ``tune``'s) and
the wall time; ``--workers N`` runs the target on a Dask LocalCluster of N workers.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from swarm_abm.runner import run_one
from swarm_abm.store import ResultsStore
from swarm_abm.tune import _Configurations, _held_out, controller_toml, make_spec


def main() -> None:
    """Tune with SMAC3 and run the held-out test."""
    from ConfigSpace import ConfigurationSpace, Float, Integer
    from smac import AlgorithmConfigurationFacade, Scenario

    ap = argparse.ArgumentParser()
    ap.add_argument("--arena", nargs="+", default=["side"])
    ap.add_argument("--test-arena", nargs="+", default=None)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--budget", type=int, default=2000)
    ap.add_argument("--ticks", type=int, default=3000)
    ap.add_argument("--robots", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--test-seeds", type=int, default=30)
    ap.add_argument("--out", type=Path, default=Path("smac-results"))
    ap.add_argument("--walltime", type=float, default=float("inf"), help="SMAC's limit, s")
    args = ap.parse_args()

    started = time.perf_counter()
    spec = make_spec(arena=args.arena, seeds=args.seeds, budget=args.budget,
                     ticks=[args.ticks], robots=[args.robots],
                     test_seeds=args.test_seeds, test_arena=args.test_arena)  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    configs = _Configurations(spec, args.out)
    start = configs.start()
    space = ConfigurationSpace(seed=args.seed)
    for d in spec.space:
        kind = Integer if d.integer else Float
        bounds = (int(d.low), int(d.high)) if d.integer else (d.low, d.high)
        space.add(kind(d.name, bounds, log=d.log, default=start[d.name]))
    jobs = configs.base_jobs
    names = [f"{j.cell}-{j.replicate}" for j in jobs]
    arenas = sorted({j.config.arena for j in jobs})
    features = {n: [float(arenas.index(j.config.arena))] for n, j in zip(names, jobs, strict=True)}
    by_name = dict(zip(names, range(len(jobs)), strict=True))
    dims = {d.name: d for d in spec.space}

    def target(config, instance: str, seed: int = 0) -> float:
        values = {k: (int(v) if dims[k].integer else float(v)) for k, v in dict(config).items()}
        (job,) = configs.jobs(values, "smac", [jobs[by_name[instance]]])
        record, _ = run_one(job.config, job.seed)
        return -record.goodness  # SMAC minimises

    scenario = Scenario(space, name="swarm-abm", output_directory=args.out / "smac",
                        deterministic=True, n_trials=args.budget, instances=names,
                        instance_features=features, seed=args.seed,
                        n_workers=args.workers, walltime_limit=args.walltime)  # fmt: skip
    client = None
    if args.workers > 1:
        from distributed import Client, LocalCluster

        client = Client(LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                     dashboard_address=None))  # fmt: skip
    facade = AlgorithmConfigurationFacade(scenario, target, overwrite=True,
                                          logging_level=40, dask_client=client)  # fmt: skip
    incumbent = facade.optimize()
    tuned = time.perf_counter() - started
    best = {k: (int(v) if dims[k].integer else float(v)) for k, v in dict(incumbent).items()}
    history = facade.runhistory
    text = controller_toml(configs.composition, {**configs.composition.parameters,
                                                 **configs.run_level(), **best},
                           header="SMAC3's incumbent")  # fmt: skip
    (args.out / "best.toml").write_text(text)
    store = ResultsStore(args.out / "store")
    test = _held_out(spec, configs, str(args.out / "best.toml"), store, None, None, False)
    summary = {"best": best, "trials": len(history), "configurations": len(history.get_configs()),
               "tuning_seconds": tuned, "wall_seconds": time.perf_counter() - started,
               "test": test.to_dict(orient="records")}  # fmt: skip
    (args.out / "smac.json").write_text(json.dumps(summary, indent=2, default=float))
    print(json.dumps(summary, indent=2, default=float))
    if client is not None:
        client.close()


if __name__ == "__main__":
    main()
