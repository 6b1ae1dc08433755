"""Helpers of the command-line tests: run `main` in-process, parse JSON strictly."""

from __future__ import annotations

import json
from typing import Any

from drillstring.cli.main import main


def _reject(constant: str) -> Any:
    raise ValueError(f"not JSON: {constant}")


def strict_json(text: str) -> Any:
    """``json.loads`` that rejects NaN and +-Infinity (not JSON, though Python writes them)."""
    return json.loads(text, parse_constant=_reject)


def run(capsys: Any, *args: str) -> tuple[int, str, str]:
    """Exit status, stdout and stderr of ``drillstring ARGS``."""
    code = main(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err
