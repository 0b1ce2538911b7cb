"""DEM companion deck (LIGGGHTS) of the infilled-joint relation.

``main(argv)`` implements ``infilljoint dem run|check``; see docs/dem.md.
Pure Python (standard library + numpy): importable without the compiled core.
"""

from .runner import Config, main

__all__ = ["Config", "main"]
