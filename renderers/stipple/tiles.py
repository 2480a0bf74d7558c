"""Recursive Wang tiles with ranked blue-noise points (after Kopf et al. 2006), generated here.

Why Wang tiles: a single periodic tile of blue noise repeats visibly on a big slice; Wang tiles
(square tiles with coloured edges, placed so touching edges have the same colour) give an
aperiodic plane from a small set. Why *recursive*: each tile also names its subdivision, an
``n x n`` grid of smaller tiles of the same set whose edges again match (a parent edge colour
always maps to the same row of child edge colours, so two parents that share an edge share
their children's edges too). Zooming in, a tile whose screen area needs more points than it
holds is replaced by its children, without bound and without storing more tiles.
Why *ranked* points: within a tile, every prefix of the point list is itself well spread
(best-candidate order, Mitchell 1991), so keeping the points of rank < density x area gives
any density, and zooming in adds points one by one instead of switching sets.

The set here: 2 colours on horizontal and 2 on vertical edges, all 16 combinations (a complete
set: any four edge colours have a tile), ``n = 3`` children a side. Tile index
``t = N + 2 E + 4 S + 8 W`` (edge colours, north = +v). Points are made for all tiles together,
rank by rank: candidate k of tile t is the one of ``CANDIDATES`` random darts farthest from the
points of rank < k of t and of every tile that may touch it (every tile whose opposite edge has
the same colour, translated next to it; every tile at the corners), so spacing holds across
tile edges in any valid tiling, not only inside a tile.

What this does not do (Kopf's full method): the points of a parent are not the union of its
children's first points, so where a tile is replaced by its children (every 9x in screen area)
the dots are a different (equally dense) set; within a level, zooming only adds dots.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

COLORS = 2
TILES = 16
SUBDIV = 3
CANDIDATES = 32
SEED = 20100611
"""Deterministic: the thesis's defence month; any fixed seed gives an equivalent set."""
DEFAULT_POINTS = 162
"""Points per tile: 18 per child cell, so a tile replaced by its children keeps >= 18 dots each
(count rounding then stays under 1/18 = 5.6 %), and the committed file stays ~25 kB."""
FILE = "wang_tiles.npz"
VERSION = 1


def tile_index(n: np.ndarray | int, e: np.ndarray | int, s: np.ndarray | int,
               w: np.ndarray | int) -> np.ndarray | int:
    """The tile with edge colours north, east, south, west (each 0 or 1)."""
    return n + 2 * e + 4 * s + 8 * w


def tile_colors(t: int) -> tuple[int, int, int, int]:
    return t & 1, (t >> 1) & 1, (t >> 2) & 1, (t >> 3) & 1


@dataclass(frozen=True, eq=False)
class TileSet:
    """``points[t, r]``: point of rank r of tile t in [0, 1)^2 (u east, v north);
    ``children[t, a, b]``: the tile in column a (u), row b (v) of t's subdivision."""

    points: np.ndarray
    children: np.ndarray
    seed: int

    @property
    def n_points(self) -> int:
        return int(self.points.shape[1])

    @property
    def subdiv(self) -> int:
        return int(self.children.shape[1])

    def save(self, path: Path) -> None:
        """Write then rename, so a crash never leaves half a tile set."""
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez_compressed(tmp, points=self.points.astype(np.float32),
                            children=self.children.astype(np.uint8), seed=np.int64(self.seed),
                            version=np.int64(VERSION))
        tmp.replace(path)

    @classmethod
    def load(cls, path: Path | str) -> TileSet:
        with np.load(path) as z:
            if int(z["version"]) != VERSION:
                raise ValueError(f"{path}: tile set version {int(z['version'])}, expected {VERSION}")
            return cls(z["points"].astype(np.float64), z["children"].astype(np.int64), int(z["seed"]))


def subdivisions(rng: np.random.Generator) -> np.ndarray:
    """(16, 3, 3) child tiles: border children take the parent edge's colour row, interior
    edges are random (but fixed per parent tile), so the children always match each other."""
    n = SUBDIV
    first = rng.integers(0, COLORS, size=n)
    rows = np.stack([first, 1 - first])  # parent edge colour -> its n child edge colours (they differ)
    children = np.zeros((TILES, n, n), dtype=np.int64)
    for t in range(TILES):
        cn, ce, cs, cw = tile_colors(t)
        # horizontal edges h[a, j]: column a, at height j (0 = parent's south, n = north)
        h = rng.integers(0, COLORS, size=(n, n + 1))
        h[:, 0], h[:, n] = rows[cs], rows[cn]
        # vertical edges v[i, b]: at x = i (0 = west, n = east), row b
        v = rng.integers(0, COLORS, size=(n + 1, n))
        v[0, :], v[n, :] = rows[cw], rows[ce]
        for a in range(n):
            for b in range(n):
                children[t, a, b] = tile_index(h[a, b + 1], v[a + 1, b], h[a, b], v[a, b])
    return children


def _neighbours() -> list[list[tuple[int, float, float]]]:
    """For each tile, (other tile, du, dv) of every placement that can touch it in a valid tiling."""
    out: list[list[tuple[int, float, float]]] = []
    for t in range(TILES):
        cn, ce, cs, cw = tile_colors(t)
        near: list[tuple[int, float, float]] = []
        for q in range(TILES):
            qn, qe, qs, qw = tile_colors(q)
            if qw == ce:
                near.append((q, 1.0, 0.0))
            if qe == cw:
                near.append((q, -1.0, 0.0))
            if qs == cn:
                near.append((q, 0.0, 1.0))
            if qn == cs:
                near.append((q, 0.0, -1.0))
            near += [(q, du, dv) for du in (-1.0, 1.0) for dv in (-1.0, 1.0)]  # corners: any tile
        out.append(near)
    return out


def generate(n_points: int = DEFAULT_POINTS, seed: int = SEED, candidates: int = CANDIDATES) -> TileSet:
    """The tile set (deterministic for a seed): subdivisions, then ranked points, rank by rank."""
    rng = np.random.default_rng(seed)
    children = subdivisions(rng)
    near = _neighbours()
    pts = np.zeros((TILES, n_points, 2), dtype=np.float64)
    for k in range(n_points):
        margin = min(1.0, 2.5 / np.sqrt(k + 1.0))  # beyond this a neighbour's point never decides
        for t in range(TILES):
            obstacles = [pts[t, :k]]
            for q, du, dv in near[t]:
                kq = k + 1 if q < t else k  # tiles before t already hold their rank-k point
                p = pts[q, :kq] + (du, dv)
                keep = np.all((p > -margin) & (p < 1 + margin), axis=1)
                obstacles.append(p[keep])
            obs = np.concatenate(obstacles)
            cand = rng.random((candidates, 2))
            if len(obs) == 0:
                pts[t, k] = cand[0]
                continue
            d2 = ((cand[:, None, :] - obs[None, :, :]) ** 2).sum(axis=2).min(axis=1)
            pts[t, k] = cand[int(np.argmax(d2))]
    return TileSet(pts, children, seed)


def package_path() -> Path:
    return Path(str(resources.files("renderers.stipple").joinpath(FILE)))


@lru_cache(maxsize=1)
def default_tiles() -> TileSet:
    """The committed tile set (``tools/make_wang_tiles.py`` writes it)."""
    return TileSet.load(package_path())
