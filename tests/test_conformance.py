"""Every registered behaviour passes the plugin conformance checker."""

import numpy as np
import pytest

from swarm_abm import registry
from swarm_abm.behaviour import Behaviour, Param, polar
from swarm_abm.conformance import ConformanceError, check_behaviour


@pytest.mark.parametrize("name", [s.name for s in registry.available()])
def test_registered_behaviour_conforms(name):
    check_behaviour(name)


class GlobalRandom(Behaviour):
    name = "global_random"

    def forces(self, view):
        return polar(0.1, np.random.uniform(-1, 1, view.size))


class WrongShape(Behaviour):
    name = "wrong_shape"

    def forces(self, view):
        return np.zeros((view.size, 3))


class Forgetful(Behaviour):
    """Keeps memory but never resets it."""

    name = "forgetful"

    def bind(self, n):
        self.count = np.zeros(n)

    def forces(self, view):
        self.count[view.idx] += 1
        return polar(0.1, self.count[view.idx] * 0.1)


class BadDefault(Behaviour):
    name = "bad_default"
    params = {"x": Param(5.0, 0.0, 1.0)}

    def forces(self, view):
        return np.zeros((view.size, 2))


@pytest.mark.parametrize(
    ("cls", "text"),
    [
        (GlobalRandom, "global random state"),
        (WrongShape, "shape"),
        (Forgetful, "reset"),
        (BadDefault, "default of parameter 'x'"),
    ],
)
def test_the_checker_catches_contract_breaches(cls, text):
    with pytest.raises(ConformanceError, match=text):
        check_behaviour(cls)
