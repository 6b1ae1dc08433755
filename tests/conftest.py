"""Shared fixtures: results of the headline runs are computed once per test session."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

import drillstring as ds

# the tests' subprocesses (commands run in a temporary folder) must import the package under
# test: a relative PYTHONPATH entry (``PYTHONPATH=src``) would name another folder there
if os.environ.get("PYTHONPATH"):
    os.environ["PYTHONPATH"] = os.pathsep.join(
        os.path.abspath(entry) if entry else entry
        for entry in os.environ["PYTHONPATH"].split(os.pathsep)
    )

# shared CI machines are noisy: hypothesis must not fail a test on wall time
settings.register_profile("drillstring", deadline=None)
settings.load_profile("drillstring")


def pytest_configure(config: pytest.Config) -> None:
    """The whole suite on several workers (``python -m pytest -q``): first compile each kernel
    specialisation once, side by side in as many processes (`kernel_warmup`), so that the
    workers and the commands they run load it from numba's cache instead of compiling the same
    one at the same time (a fresh clone on 2 cores: about a minute less). On a warm cache it
    only loads them (about 2 s); a chosen test or a single process skips it."""
    workers = getattr(config.option, "numprocesses", None)
    whole_suite = config.args_source == pytest.Config.ArgsSource.TESTPATHS
    if hasattr(config, "workerinput") or not whole_suite or not workers or workers < 2:
        return
    warmup = Path(__file__).with_name("kernel_warmup.py")
    runs = [
        subprocess.Popen([sys.executable, str(warmup), str(k), str(workers)])
        for k in range(workers)
    ]
    for run in runs:  # (a failing run only costs time: the test that needs it compiles it)
        run.wait()


@pytest.fixture(scope="session")
def headline() -> dict[str, ds.SimulationResult]:
    """Both models at the paper's headline case (W0 = 192 kN, 80 RPM, vertical well)."""
    return {name: ds.simulate(name) for name in ("benchmark", "ast")}
