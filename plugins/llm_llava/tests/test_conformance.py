"""The core's interpreter conformance kit, run on the in-process and the OpenAI-server backends.

SmolLM2-135M does not claim ``exact``: the kit checks the form of every
answer (names from the scene, matched flag, rationale, echoed purpose).
"""

from __future__ import annotations

import pytest

from poel_core.testing import InterpreterConformance


class TestLocalConformance(InterpreterConformance):
    capabilities = {"text"}

    @pytest.fixture
    def interpreter(self, local):
        return local


class TestOpenAIServerConformance(InterpreterConformance):
    capabilities = {"text"}

    @pytest.fixture
    def interpreter(self, openai):
        return openai
