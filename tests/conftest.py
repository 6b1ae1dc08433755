"""Shared fixtures: results of the headline runs are computed once per test session."""

from __future__ import annotations

import pytest

import drillstring as ds


@pytest.fixture(scope="session")
def headline() -> dict[str, ds.SimulationResult]:
    """Both models at the paper's headline case (W0 = 192 kN, 80 RPM, vertical well)."""
    return {name: ds.simulate(name) for name in ("benchmark", "ast")}
