"""Fixtures of the cross-backend checks: a candidate simulator, the PyBullet reference, and the pair.

The reference is whatever the registry builds under ``REFERENCE`` (the
``sim_pybullet`` plugin); the kit itself imports no physics engine. Every
simulator is built once per test class (building PyBullet or compiling MJCF
is the slow part) and reset by each test that uses it.

A test that needs an optional part of the protocol asks for it with the
``needs`` mark; a candidate that does not claim it is skipped with the
reason, as in the single-backend kit. The checks that take ``sim`` or
``pair`` push states with ``set_state``, so they always need that one.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, ClassVar

import pytest

from poel_core.registry import get_registry

REFERENCE = "pybullet"  # the simulator every other one is held to


@dataclass
class Pair:
    """Two simulators by name: ``a`` is the reference, ``b`` the candidate."""

    a: str
    b: str
    sim_a: Any
    sim_b: Any

    def __iter__(self) -> Iterator[tuple[str, Any]]:
        return iter(((self.a, self.sim_a), (self.b, self.sim_b)))


def build(name: str) -> Any:
    """A simulator from the registry, or a one-line failure naming what to install."""
    registry = get_registry()
    if name not in registry.names("simulator"):
        pytest.fail(f"simulator {name!r} is not installed (installed: {registry.names('simulator')}); the "
                    f"cross-backend checks need it (pip install the package that registers it)", pytrace=False)
    return registry.create("simulator", name)


class SimulatorFixtures:
    """``simulator`` (the candidate, by ``simulator_name``), ``sim`` (it, reset) and ``sim_name``.

    ``capabilities`` defaults to the candidate's registered record; ``known_gaps``
    maps a check's name to the reason it is a known difference: that check
    becomes ``xfail(strict=True)``, so a gap that closes fails until its
    entry is removed.
    """

    simulator_name: ClassVar[str] = ""
    capabilities: ClassVar[frozenset[str] | set[str] | None] = None
    known_gaps: ClassVar[dict[str, str]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        unknown = sorted(name for name in cls.known_gaps if not callable(getattr(cls, name, None)))
        if unknown:
            raise TypeError(f"{cls.__name__}.known_gaps names no check of the kit: {unknown}")

    @pytest.fixture(autouse=True)
    def _known_gap(self, request: pytest.FixtureRequest) -> None:
        reason = self.known_gaps.get(request.function.__name__)
        if reason:  # a mark added before the call is honoured, strictness included
            request.node.add_marker(pytest.mark.xfail(strict=True, reason=f"known difference: {reason}"))

    def candidate_capabilities(self) -> frozenset[str]:
        if self.capabilities is not None:
            return frozenset(self.capabilities)
        return get_registry().get("simulator", self.simulator_name).capabilities

    def check_needs(self, request: pytest.FixtureRequest, names: dict[str, frozenset[str]]) -> None:
        needed = {"set_state"}
        for mark in request.node.iter_markers("needs"):
            needed |= set(mark.args)
        for name, caps in names.items():
            missing = needed - caps
            if missing:
                pytest.skip(f"simulator {name!r} does not claim {sorted(missing)}")

    @pytest.fixture(scope="class")
    @classmethod
    def sim_name(cls) -> str:
        if not cls.simulator_name:
            pytest.fail(f"{cls.__name__} must set simulator_name (the simulator's registry name)", pytrace=False)
        return cls.simulator_name

    @pytest.fixture(scope="class")
    @classmethod
    def simulator(cls, sim_name: str) -> Iterator[Any]:
        sim = build(sim_name)
        yield sim
        sim.close()

    @pytest.fixture
    def sim(self, simulator: Any, sim_name: str, request: pytest.FixtureRequest) -> Any:
        self.check_needs(request, {sim_name: self.candidate_capabilities()})
        simulator.reset(seed=0)
        return simulator


class PairFixtures(SimulatorFixtures):
    """Adds ``reference`` (PyBullet) and ``pair`` (reference and candidate, both reset)."""

    @pytest.fixture(scope="class")
    @classmethod
    def reference(cls) -> Iterator[Any]:
        sim = build(REFERENCE)
        yield sim
        sim.close()

    @pytest.fixture
    def pair(self, reference: Any, simulator: Any, sim_name: str, request: pytest.FixtureRequest) -> Pair:
        self.check_needs(request, {REFERENCE: get_registry().get("simulator", REFERENCE).capabilities,
                                   sim_name: self.candidate_capabilities()})
        p = Pair(REFERENCE, sim_name, reference, simulator)
        for _, s in p:
            s.reset(seed=0)
        return p
