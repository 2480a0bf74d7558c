"""Blue-noise stipples for gray matter on the cutting planes: recursive Wang tiles (``tiles``),
the per-frame walk of their hierarchy (``walk``), measurements (``measure``) and the trade table
``touchframe bench tradeoffs`` prints (``trade``)."""

from renderers.stipple.tiles import TileSet, default_tiles, generate

__all__ = ["TileSet", "default_tiles", "generate"]
