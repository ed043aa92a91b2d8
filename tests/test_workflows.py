"""Python workflows as researchers run them: notebook behaviours, scripts, interrupted runs.

The two workflows of issue 16 run as real subprocesses: a behaviour registered in
``python -c`` (as a notebook cell registers it) through ``swarm_abm.compare`` on
worker processes, and a script that calls ``compare`` without the main guard.
"""

import json
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from swarm_abm import Behaviour, SwarmModel
from swarm_abm.errors import BehaviourError, SwarmConfigError
from swarm_abm.registry import REGISTRY, Registry
from swarm_abm.sweep import ESTIMATE_AFTER, run_progress, unguarded_main_call

ZIGZAG = '''
import numpy as np
import swarm_abm
from swarm_abm import Behaviour, register

@register
class Zigzag2(Behaviour):
    """Turn left, then right, every ten ticks."""
    name = "zigzag2"
    kind = "walk"
    def forces(self, view):
        out = np.zeros((view.size, 2))
        out[:, 0] = 0.1
        out[:, 1] = np.where(view.t % 20 < 10, 0.5, -0.5)
        return out
'''


def python(code: str, *args, timeout: float = 300, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args, *([] if args else ["-c", code])],
                          capture_output=True, text=True, timeout=timeout,
                          cwd=cwd)  # fmt: skip


def test_a_behaviour_registered_in_python_c_runs_in_the_compare_workers():
    code = ZIGZAG + textwrap.dedent("""
        res = swarm_abm.compare(["zigzag2", "ballistic"], robots=[8], seeds=2, ticks=150,
                                root_seed=5, jobs=2, progress=False)
        print(sorted(res.summary["walk"]), int(res.summary["runs"].sum()), res.complete)
    """)
    out = python(code)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "['ballistic', 'zigzag2'] 4 True"


def test_runs_that_fail_in_the_workers_raise_naming_the_walk_and_the_first_error():
    code = ZIGZAG.replace("return out", "raise RuntimeError('zigzag is broken')") + textwrap.dedent(
        """
        from swarm_abm.sweep import RunsFailedError
        try:
            swarm_abm.compare(["zigzag2", "ballistic"], robots=[8], seeds=2, ticks=150,
                              root_seed=5, jobs=2, progress=False)
        except RunsFailedError as err:
            print("RAISED", err)
            print("PARTIAL", sorted(err.partial.summary["walk"]))
            text = err.partial.text()  # one walk finished: its table, no pair to test
            print("TEXT", "ballistic" in text, "Wilcoxon" in text)
        """
    )
    out = python(code)
    assert out.returncode == 0, out.stderr
    raised = next(line for line in out.stdout.splitlines() if line.startswith("RAISED"))
    assert raised.startswith("RAISED 2 runs FAILED (zigzag2: 2 of 2); first failure: seed ")
    assert "RuntimeError: zigzag is broken" in raised
    assert "unknown behaviour" not in raised
    assert "PARTIAL ['ballistic']" in out.stdout
    assert "TEXT True False" in out.stdout


def test_a_script_without_the_main_guard_stops_at_once_with_the_guard_to_add(tmp_path):
    script = tmp_path / "study.py"
    script.write_text(
        ZIGZAG
        + textwrap.dedent("""
        print("top level ran")
        swarm_abm.compare(["levy", "ballistic"], robots=[8], seeds=2, ticks=100, jobs=2)
    """)
    )
    start = time.monotonic()
    out = python("", str(script), timeout=120)
    assert time.monotonic() - start < 60  # no worker was started, nothing respawns
    assert out.returncode == 1
    last = out.stderr.strip().splitlines()[-1]
    line = (
        script.read_text()
        .splitlines()
        .index('swarm_abm.compare(["levy", "ballistic"], robots=[8], seeds=2, ticks=100, jobs=2)')
        + 1
    )
    assert f"{script}, line {line} starts worker processes at the script's top level" in last
    assert 'if __name__ == "__main__":' in last and "jobs=1" in last
    assert out.stdout.count("top level ran") == 1


def test_the_same_script_with_the_main_guard_runs(tmp_path):
    script = tmp_path / "study.py"
    script.write_text(
        ZIGZAG
        + textwrap.dedent("""
        def main():
            res = swarm_abm.compare(["zigzag2", "ballistic"], robots=[8], seeds=2, ticks=100,
                                    jobs=2, progress=False)
            print("runs", int(res.summary["runs"].sum()))

        if __name__ == "__main__":
            main()
    """)
    )
    out = python("", str(script))
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "runs 4"


def test_a_script_read_from_standard_input_runs_on_worker_processes(tmp_path):
    # python - < script.py: __main__.__file__ is "<stdin>", which spawn would run again in
    # each worker (FileNotFoundError) unless the workers start without it
    code = ZIGZAG + textwrap.dedent("""
        res = swarm_abm.compare(["zigzag2", "ballistic"], robots=[8], seeds=2, ticks=100,
                                root_seed=5, jobs=2, progress=False)
        print("runs", int(res.summary["runs"].sum()), res.complete)
    """)
    out = subprocess.run([sys.executable, "-"], input=code, capture_output=True, text=True,
                         timeout=300, cwd=tmp_path)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "runs 4 True"
    assert "Traceback" not in out.stderr


def test_a_call_from_a_notebook_or_python_c_is_never_taken_for_an_unguarded_script():
    assert unguarded_main_call() is None  # pytest's own __main__ calls from a function


class _Walk(Behaviour):
    """Stands still."""

    name = "test_walk"
    kind = "walk"

    def forces(self, view):
        return np.zeros((view.size, 2))


def notebook_class(name: str, **attrs) -> type:
    """A behaviour class as a notebook cell defines it (module ``__main__``: sent by value)."""
    return type("Cell", (_Walk,), {"name": name, "__module__": "__main__", **attrs})


def test_a_registration_that_cannot_be_sent_says_so_in_the_worker_not_unknown_name():
    import threading

    REGISTRY.register(notebook_class("test_unpicklable", lock=threading.Lock()))
    REGISTRY.register(notebook_class("test_sendable", speed=0.25))
    try:
        shipment = REGISTRY.shipment()
    finally:
        REGISTRY.unregister("test_unpicklable")
        REGISTRY.unregister("test_sendable")
    worker = Registry(entry_points=lambda: [])
    worker.receive(shipment)
    assert worker.get("test_sendable").factory.speed == 0.25  # sent by value
    with pytest.raises(SwarmConfigError) as err:
        worker.get("test_unpicklable")
    text = str(err.value)
    assert "registered in the calling process only" in text and "lock" in text
    assert "jobs=1" in text and "entry point" in text


def test_a_shipped_registration_keeps_a_workers_own_class_of_that_name():
    own = notebook_class("test_own")
    worker = Registry(entry_points=lambda: [])
    worker.register(own)  # as a spawned worker re-running a script's @register
    REGISTRY.register(notebook_class("test_own", speed=1.0))
    try:
        shipment = REGISTRY.shipment()
    finally:
        REGISTRY.unregister("test_own")
    worker.receive(shipment)
    assert worker.get("test_own").factory is own


class _Dies(Behaviour):
    """A plugin that kills its process (as the out-of-memory killer would)."""

    name = "test_dies"
    kind = "walk"

    def forces(self, view):
        import os

        os._exit(3)


def test_a_worker_that_dies_fails_the_runs_left_instead_of_hanging():
    from swarm_abm.runner import RunConfig
    from swarm_abm.sweep import Job, run_jobs

    REGISTRY.register(_Dies)
    try:
        jobs = [Job(RunConfig(robots=4, ticks=300, walk="test_dies"), s, 0, s, "dies")
                for s in range(4)]  # fmt: skip
        result = run_jobs(jobs, processes=2, progress=False)
    finally:
        REGISTRY.unregister(_Dies.name)
    assert not result.records and len(result.failures) == 4
    errors = {error for _, error in result.failures}
    assert errors == {"a worker process ended abruptly (exit code 3) (killed, or out of memory?); "
                      "the runs not finished are recorded as failed, and a sweep into a store "
                      "reruns them"}  # fmt: skip


def test_workers_that_die_importing_the_main_script_say_so(tmp_path):
    # the top level fails in a worker only (it re-imports the script under another name)
    script = tmp_path / "study.py"
    script.write_text(
        textwrap.dedent("""
        import swarm_abm
        from swarm_abm.runner import RunConfig
        from swarm_abm.sweep import Job, run_jobs

        if __name__ != "__main__":
            raise SystemExit(4)

        jobs = [Job(RunConfig(robots=4, ticks=30), s, 0, s, "x") for s in range(2)]
        if __name__ == "__main__":
            print(run_jobs(jobs, processes=2, progress=False).failures[0][1])
    """)
    )
    out = python("", str(script), timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("the worker processes stopped while starting (exit code 4): "
                                 f"each imports the main script {script} again")  # fmt: skip


def test_the_time_left_appears_only_after_the_first_wave_and_enough_runs_after_it():
    bar = run_progress(total=40, enabled=False, workers=2)
    shown = []
    for _ in range(12):
        bar.update(True)
        shown.append(bar.left(time.monotonic() + 1.0) is not None)
    # the first wave (2 runs, one per worker) is left out; then ESTIMATE_AFTER runs are needed
    first = shown.index(True) + 1
    assert first == 2 + ESTIMATE_AFTER
    assert all(shown[first - 1 :])


def test_a_round_of_runs_arriving_at_once_gives_no_time_left_from_an_instant():
    # tune's display: a round (one run per worker) at once, after a resumed part
    from swarm_abm.console import Progress

    bar = Progress(2000, "run", enabled=False, warm=2, measured=3, initial=40)
    start = time.monotonic()
    bar.update(units=20)  # ends the warm-up: no rate yet, whatever came with it
    assert bar.left(start + 1.0) is None
    bar.update(units=20)
    left = bar.left(bar.warm_at + 10.0)  # 20 runs in 10 s: 2 a second
    assert left == pytest.approx((2000 - 80) / 2.0)


class _Flat(Behaviour):
    """A plugin's mistake: one number per robot instead of (length, angle)."""

    name = "test_flat_forces"
    kind = "walk"

    def forces(self, view):
        return np.full(view.size, 0.1)


class _NotFinite(Behaviour):
    """Another: a NaN angle."""

    name = "test_nan_forces"
    kind = "walk"

    def forces(self, view):
        out = np.zeros((view.size, 2))
        out[:, 1] = np.nan
        return out


@pytest.mark.parametrize(
    "plugin, words",
    [(_Flat, "forces have shape (1,), expected (1, 2)"), (_NotFinite, "non-finite forces")],
)
def test_a_plugins_bad_forces_are_stopped_at_the_boundary_in_the_checkers_words(plugin, words):
    REGISTRY.register(plugin)
    try:
        model = SwarmModel(robots=6, ticks=50, walk=plugin.name, rng=1)
        with pytest.raises(BehaviourError) as err:
            model.run()
    finally:
        REGISTRY.unregister(plugin.name)
    assert f"behaviour {plugin.name!r}" in str(err.value) and words in str(err.value)
    assert "TypingError" not in str(err.value)


def cli(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "swarm_abm.cli", *args], capture_output=True,
                          text=True, **kwargs)  # fmt: skip


def test_a_run_record_states_the_resolved_values_of_every_parameter(tmp_path):
    out = tmp_path / "run.parquet"
    res = cli("run", "--robots", "6", "--ticks", "40", "--seed", "3", "--out", str(out))
    assert res.returncode == 0, res.stderr
    config = json.loads((tmp_path / "run.parquet.json").read_text())["config"]
    assert config["cluster_size"] == 3 and config["boxes"] == 10 and config["join"] == "always"
    assert None not in (config["cluster_size"], config["boxes"], config["join"])


def test_a_compare_record_and_header_state_the_resolved_join_rule_and_boxes(tmp_path):
    res = cli("compare", "--walk", "levy", "ballistic", "--robots", "6", "--seeds", "2",
              "--ticks", "40", "--jobs", "1", "--out-dir", str(tmp_path / "cmp"))  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "  join always" in res.stdout.splitlines()[0]
    meta = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    assert meta["join"] == "always"
    assert [c["boxes"] for c in meta["cells"]] == [10]


def test_an_interrupted_run_is_flagged_and_scored_over_the_ticks_it_ran(tmp_path):
    from swarm_abm.metrics import goodness

    out = tmp_path / "x.parquet"
    proc = subprocess.Popen([sys.executable, "-m", "swarm_abm.cli", "run", "--ticks", "300000",
                             "--seed", "4", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)  # fmt: skip
    # after the first progress line (past any first-time compile), press Ctrl-C
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if line.startswith("swarm-abm: tick "):
            break
    proc.send_signal(signal.SIGINT)
    stdout, rest = proc.communicate(timeout=120)
    stderr = "".join(seen) + rest
    assert proc.returncode == 130, stderr
    record = json.loads((tmp_path / "x.parquet.json").read_text())
    assert record["interrupted"] is True and 0 < record["ticks_run"] < 300000
    times = record["exploration_times"]
    assert max(times) <= record["ticks_run"]
    assert record["goodness"] == pytest.approx(
        goodness(times, record["ticks_run"], explored=record["explored"])
    )
    assert f"over the {record['ticks_run']} ticks run" in stderr


def test_ctrl_c_during_a_run_stops_it_after_the_tick_under_way_never_inside_one():
    # raised while Numba converts a tick's arguments, KeyboardInterrupt crashed the process
    model = SwarmModel(robots=4, ticks=50, rng=2)
    with pytest.raises(KeyboardInterrupt):
        model.run(lambda tick: signal.raise_signal(signal.SIGINT) if tick == 10 else None)
    assert model.steps == 11 and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    ignoring = SwarmModel(robots=4, ticks=50, rng=2)
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a sweep's worker has it
    try:
        ignoring.run(lambda tick: signal.raise_signal(signal.SIGINT) if tick == 10 else None)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert ignoring.steps == 50


def test_a_tick_interrupted_while_its_data_is_added_leaves_no_column_longer():
    model = SwarmModel(robots=4, ticks=20, rng=2)
    model.step()
    collector = model.datacollector

    class Interrupted(list):
        def append(self, value):
            raise KeyboardInterrupt

    # Ctrl-C while the last column is appended to, after the others were
    last = list(collector._builtin)[-1]
    collector.model_vars[last] = collector._columns[-1] = Interrupted(collector._columns[-1])
    with pytest.raises(KeyboardInterrupt):
        collector.collect(model)
    assert len({len(c) for c in collector.model_vars.values()}) == 1
    collector.model_vars[last] = collector._columns[-1] = list(collector._columns[-1])
    collector.collect(model)
    frame = collector.get_model_vars_dataframe()
    assert len(frame) == 3 and frame.index.tolist() == [0, 1, 2]
