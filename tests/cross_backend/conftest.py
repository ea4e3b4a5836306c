"""Fixtures over every installed simulator backend, so a new simulator gets these tests for free.

Two parametrisations come from the registry, not from a list here:

* ``sim_name``: each installed simulator alone, checked against the core's
  reference (kinematics, scene data, camera projection);
* ``pair``: every pair from ``itertools.combinations`` of them, checked
  against each other. With one simulator installed there are no pairs and
  pytest reports those tests as having an empty parameter set.

Simulators are built once per session (building PyBullet or compiling MJCF
is the slow part) and reset by each test that uses them. Tests that need an
optional part (``set_state``, ``depth``, ``segmentation``) ask for it with
the ``needs`` mark; a backend that does not claim that capability is
skipped with the reason, as in the conformance kit.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import pytest

from poel_core.registry import get_registry

SIMULATORS: list[str] = get_registry().names("simulator")
PAIRS: list[tuple[str, str]] = list(itertools.combinations(SIMULATORS, 2))


@dataclass
class Pair:
    """Two simulator names and their shared instances."""

    a: str
    b: str
    sim_a: object
    sim_b: object

    def __iter__(self):
        return iter(((self.a, self.sim_a), (self.b, self.sim_b)))


def capabilities(name: str) -> frozenset[str]:
    return get_registry().get("simulator", name).capabilities


def _check_needs(request: pytest.FixtureRequest, names: tuple[str, ...]) -> None:
    needed = {"set_state"}  # every cross test pushes states into the simulators
    for mark in request.node.iter_markers("needs"):
        needed |= set(mark.args)
    for name in names:
        missing = needed - capabilities(name)
        if missing:
            pytest.skip(f"simulator {name!r} does not claim {sorted(missing)}")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "needs(*capabilities): simulator capabilities a cross-backend test uses")


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "sim_name" in metafunc.fixturenames:
        metafunc.parametrize("sim_name", SIMULATORS, scope="session")
    if "pair_names" in metafunc.fixturenames:
        metafunc.parametrize("pair_names", PAIRS, ids=["-".join(p) for p in PAIRS], scope="session")


@pytest.fixture(scope="session")
def simulators():
    """Name -> one shared simulator instance, created on first use."""
    built: dict[str, object] = {}

    def get(name: str):
        if name not in built:
            built[name] = get_registry().create("simulator", name)
        return built[name]

    yield get
    for sim in built.values():
        sim.close()


@pytest.fixture
def sim(simulators, sim_name, request):
    """One simulator, reset."""
    _check_needs(request, (sim_name,))
    s = simulators(sim_name)
    s.reset(seed=0)
    return s


@pytest.fixture
def pair(simulators, pair_names, request) -> Pair:
    """Two simulators, both reset."""
    _check_needs(request, pair_names)
    a, b = pair_names
    p = Pair(a, b, simulators(a), simulators(b))
    for _, s in p:
        s.reset(seed=0)
    return p
