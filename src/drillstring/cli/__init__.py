"""Command line: one module per command group, sharing option definitions. The top layer: it
may import every other subpackage (lazily, so that ``--help`` stays fast)."""

from drillstring.cli.main import main

__all__ = ["main"]
