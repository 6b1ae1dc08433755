"""The requirements of a `.ci/run` mode, read from pyproject.toml (one per line, on stdout).

    python .ci/requirements.py lowest   # constraints: each runtime dependency at its lower bound
    python .ci/requirements.py newest   # every dependency and extra without its upper bound

``lowest`` pins the project's own runtime dependencies (``[project] dependencies``) at the
oldest release they admit, so that `.ci/run` checks the lower bounds; their own dependencies
and the test, docs and lint tools are resolved as usual. ``newest`` drops the upper bounds
(the newest releases, not yet admitted), so that a release that breaks the project is seen
before the caps are raised.
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"
EXTRAS = ("test", "docs", "lint")


def _lowest(requirement: str) -> str:
    """``name[extras]==lower`` of ``name[extras]>=lower,<upper``."""
    match = re.fullmatch(r"([A-Za-z0-9_.\-]+)(\[[^\]]*\])?>=([^,]+)(,.*)?", requirement)
    if match is None:
        raise SystemExit(f"{PYPROJECT}: {requirement!r} has no lower bound '>=': give it one")
    name, _, lower, _ = match.groups()
    return f"{name}=={lower}"


def _uncapped(requirement: str) -> str:
    """``requirement`` without its ``<`` bounds."""
    name, _, bounds = requirement.partition(">=")
    return name + ">=" + ",".join(b for b in bounds.split(",") if not b.startswith("<"))


def main(mode: str) -> None:
    project = tomllib.loads(PYPROJECT.read_text())["project"]
    runtime = project["dependencies"]
    if mode == "lowest":
        lines = [_lowest(r) for r in runtime]
    elif mode == "newest":
        extras = [r for extra in EXTRAS for r in project["optional-dependencies"][extra]]
        lines = [_uncapped(r) for r in runtime + extras]
    else:
        raise SystemExit(f"mode = {mode!r} is invalid: give lowest or newest")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) == 2 else "")
