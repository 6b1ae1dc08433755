"""Reading TOML files (parameter sets, study files, rig files) with one set of error messages.

`parse_toml` turns bytes into a document or raises `TomlError` whose text says what is wrong
(the byte and line of text that is not UTF-8, tomllib's message with line and column for bad
syntax); `read_toml` adds the checks of the file itself and phrases every problem as an
`InputError` naming the file. Base layer: imports only `drillstring.errors`.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from drillstring.errors import InputError


class TomlError(ValueError):
    """Bytes that are not a TOML document; the message says why and where."""


def parse_toml(data: bytes) -> dict[str, Any]:
    """The TOML document in ``data`` (UTF-8 text)."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise TomlError(
            f"byte 0x{data[error.start]:02x} at line {line} is not UTF-8 text"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:  # the message ends "(at line L, column C)"
        raise TomlError(f"malformed TOML: {error}") from None
    except RecursionError:
        raise TomlError("malformed TOML: nested too deeply") from None


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The TOML document of the file ``path``; ``what`` names the file's role in messages
    ("parameter file", "study file", ...). Every problem raises `InputError` naming the path."""
    if not path.exists():
        raise InputError(f"{what} not found: tried '{path}'")
    if not path.is_file():
        raise InputError(f"{what} '{path}' is not a regular file: expected a TOML file")
    try:
        data = path.read_bytes()
    except OSError as error:
        raise InputError(f"{what} '{path}' cannot be read ({error.strerror or error})") from None
    try:
        return parse_toml(data)
    except TomlError as error:
        raise InputError(f"{what} '{path}' is invalid: {error}: expected a TOML file") from None
