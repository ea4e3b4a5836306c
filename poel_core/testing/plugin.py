"""The pytest11 entry point: makes the conformance mixins' fixtures and marks available."""

from __future__ import annotations


def pytest_configure(config) -> None:
    config.addinivalue_line("markers", "conformance: a POEL backend conformance check")
    config.addinivalue_line("markers", "slow: takes more than a few seconds; run with 'make test-slow'")
    config.addinivalue_line("markers", "needs(*capabilities): simulator capabilities a cross-backend check uses")
