"""The behaviour registry: entry points, the decorator, errors, the plugins listing."""

import importlib.metadata as md
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from swarm_abm import registry
from swarm_abm.behaviour import Behaviour, Param, polar
from swarm_abm.errors import SwarmConfigError
from swarm_abm.registry import PluginWarning, Registry

BUILTINS = {
    "ballistic",
    "brownian",
    "levy",
    "correlated",
    "levy_correlated",
    "tangential_avoidance",
    "wall_field",
    "phototaxis",
}


def ep(name, value):
    return md.EntryPoint(name, value, registry.GROUP)


def test_builtins_are_registered_through_our_own_entry_points():
    ours = {
        e.name: e.value
        for e in md.entry_points(group=registry.GROUP)
        if e.value.startswith("swarm_abm.behaviours.")
    }
    assert BUILTINS <= set(ours)
    for name in BUILTINS:
        spec = registry.get(name)
        assert spec.via == "entry point" and spec.origin.startswith("swarm-abm ")


def test_unknown_name_answers_with_the_close_matches():
    with pytest.raises(SwarmConfigError) as err:
        registry.get("levvy")
    assert "did you mean 'levy'" in str(err.value)
    assert "ballistic" in str(err.value)  # the known names are listed


def test_a_plugin_that_fails_to_import_is_a_warning_and_the_others_keep_working():
    reg = Registry(
        entry_points=lambda: [
            ep("ballistic", "swarm_abm.behaviours.ballistic:Ballistic"),
            ep("broken", "no_such_module_xyz:Walk"),
            ep("notaclass", "math:pi"),
        ]
    )
    with pytest.warns(PluginWarning) as record:
        names = reg.names()
    assert names == ["ballistic"]
    messages = [str(w.message) for w in record]
    assert any("'broken'" in m and "no_such_module_xyz" in m for m in messages)
    assert any("'notaclass'" in m for m in messages)
    assert reg.make("ballistic").forces is not None
    assert len(reg.failures) == 2


def test_discovery_is_lazy_and_happens_once_until_refreshed():
    calls = []

    def eps():
        calls.append(1)
        return [ep("ballistic", "swarm_abm.behaviours.ballistic:Ballistic")]

    reg = Registry(entry_points=eps)
    assert calls == []
    reg.get("ballistic")
    reg.get("ballistic")
    assert calls == [1]
    reg.refresh()
    reg.names()
    assert calls == [1, 1]


def test_two_packages_claiming_one_name_is_an_error_naming_both():
    reg = Registry(
        entry_points=lambda: [
            ep("walk", "swarm_abm.behaviours.ballistic:Ballistic"),
            ep("walk", "swarm_abm.behaviours.walks:LevyWalk"),
        ]
    )
    with pytest.raises(SwarmConfigError, match="several packages"):
        reg.get("walk")
    assert "walk" not in [s.name for s in reg.available()]


def test_decorator_registers_a_class_and_a_duplicate_name_is_an_error():
    reg = Registry(
        entry_points=lambda: [ep("ballistic", "swarm_abm.behaviours.ballistic:Ballistic")]
    )

    @reg.register
    class Circle(Behaviour):
        """Drive in circles."""

        name = "circle"
        kind = "walk"
        params = {"turn": Param(0.5, 0.0, 3.0)}

        def forces(self, view):
            return polar(0.1, np.full(view.size, self.values["turn"]))

    assert reg.get("circle").factory is Circle and reg.get("circle").via == "decorator"
    assert reg.make("circle", turn=1.0).values == {"turn": 1.0}
    with pytest.raises(SwarmConfigError, match="already registered"):
        reg.register(type("Other", (Circle,), {"name": "circle"}))
    with pytest.raises(SwarmConfigError, match="already registered"):
        reg.register(type("Mine", (Circle,), {"name": "x"}), name="ballistic")


def test_re_running_a_notebook_cell_may_register_the_same_definition_again():
    reg = Registry(entry_points=list)
    for _ in range(2):

        class Again(Behaviour):
            name = "again"

            def forces(self, view):
                return np.zeros((view.size, 2))

        reg.register(Again)
    assert reg.get("again").factory is Again


def test_a_per_robot_function_becomes_a_behaviour():
    reg = Registry(entry_points=list)

    @reg.register(name="wiggle", kind="walk", params={"amp": Param(0.3, 0.0, 1.0)})
    def wiggle(robot, rng, memory, amp):
        memory["n"] = memory.get("n", 0) + 1
        return 0.1, amp if memory["n"] % 2 else -amp

    assert issubclass(wiggle, Behaviour) and wiggle.kind == "walk"
    from swarm_abm.conformance import check_behaviour

    check_behaviour(wiggle)


@pytest.mark.parametrize(
    ("params", "text"),
    [
        ({"alpha": 2.5}, "(0, 2]"),
        ({"alpha": "x"}, "must be a number"),
        ({"beta": 1.0}, "no parameter 'beta'"),
    ],
)
def test_bad_parameters_name_the_behaviour_and_the_allowed_values(params, text):
    with pytest.raises(SwarmConfigError) as err:
        registry.make("levy", **params)
    assert "levy" in str(err.value) and text in str(err.value)


def test_the_example_plugin_package_is_discovered_when_installed():
    names = [e.name for e in md.entry_points(group=registry.GROUP)]
    if "spiral" not in names:
        if os.environ.get("CI"):
            pytest.fail("tests/plugin_example is not installed: the test command must install it")
        pytest.skip("install tests/plugin_example to run this test (the README command does)")
    out = subprocess.run(
        [sys.executable, "-m", "swarm_abm.cli", "plugins"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "spiral  [walk]  from swarm-abm-example-plugin 0.1.0" in out
    assert "zigzag  [walk]  from swarm-abm-example-plugin 0.1.0" in out
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert registry.get("spiral").origin == "swarm-abm-example-plugin 0.1.0"


def test_plugins_lists_name_kind_parameters_and_package(capsys):
    from swarm_abm.cli import main

    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "levy  [walk]  from swarm-abm 0.1.0 (entry point)" in out
    assert "alpha = 1.5  in (0, 2]" in out
    assert "tangential_avoidance  [avoidance]" in out


def test_swarm_abm_plugins_warns_about_a_name_claimed_twice(monkeypatch, capsys):
    from swarm_abm.cli import main

    reg = Registry(
        entry_points=lambda: [
            ep("ballistic", "swarm_abm.behaviours.ballistic:Ballistic"),
            ep("ballistic", "swarm_abm.behaviours.walks:LevyWalk"),
            ep("levy", "swarm_abm.behaviours.walks:LevyWalk"),
        ]
    )
    monkeypatch.setattr(registry, "REGISTRY", reg)
    monkeypatch.setattr(registry, "available", reg.available)
    assert main(["plugins"]) == 0
    out = capsys.readouterr()
    assert "levy" in out.out and "ballistic  [" not in out.out
    assert "swarm-abm: warning: behaviour 'ballistic' is claimed by several packages" in out.err
