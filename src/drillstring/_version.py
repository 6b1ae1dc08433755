"""Version of drillstring (the lowest layer: every module may import it)."""

__version__ = "0.2.0"
