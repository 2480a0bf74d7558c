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
Why *nested* (Kopf's progressive point sets across levels): a tile's ``N = n^2 m`` points are
exactly its children's first ``m`` points, scaled into their cells, and its own first ``m`` are
the ones its parent holds in its cell. A tile is replaced by its children when it needs more
than ``N`` points, i.e. when it shows all ``N``; each child then shows at least its first ``m``
(``walk`` keeps that floor), which are those very dots, and adds its next ranks from there. So
zooming in only ever adds dots, across subdivision switches too (``tests/test_stipple.py``
sweeps zoom 1 -> 10, two switches, and loses none).

The set here: 2 colours on horizontal and 2 on vertical edges, all 16 combinations (a complete
set: any four edge colours have a tile), ``n = 3`` children a side, ``m = 18``. Tile index
``t = N + 2 E + 4 S + 8 W`` (edge colours, north = +v). Built bottom-up by rank, with no fixed
point to search: rank 0 of each tile is its rank-0 child's rank 0, one cell down, forever (a
contraction whose fixed point is exact in float64: ``_first_points``); rank k < m of a tile is
chosen among its children's ranks < k (made by then); then the remaining ``N - m`` points of each
tile (its children's other first points) are ranked after its first ``m``. Every choice is the
best candidate (Mitchell 1991) of that pool for all tiles together, rank by rank: the one
farthest from the points of rank < k of the tile and of every tile that may touch it (every
tile whose opposite edge has the same colour, translated next to it; every tile at the corners),
so spacing holds across tile edges in any valid tiling, not only inside a tile. The Wang edge
constraints are the same as without nesting: they decide only which child tiles a tile has;
the nesting decides only which of the children's points a tile takes.

What it costs: candidates come from the children's points instead of free random darts, so
the first ranks have fewer choices (rank 1: 9 candidates); the blue-noise statistics stay those
of the unnested set (``touchframe.commands.bench.stipple_trade``: nn ratio ~1.6, nn cv ~0.12 vs 1.0 / 0.52 for
random points). Below the root a tile always shows its ``m`` inherited dots even where
perspective gives it less area than that (a far corner of a slanted slice just after a switch):
there the count runs slightly over the density until the tile's area catches up.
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
SEED = 20100611
"""Deterministic: the thesis's defence month; any fixed seed gives an equivalent set."""
FIRST_SPACING = 0.3
"""Least distance (tile sides) of the tiles' first points in any tiling (``_first_points``)."""
DEFAULT_POINTS = 162
"""Points per tile: 18 per child cell, so a tile replaced by its children keeps >= 18 dots each
(count rounding then stays under 1/18 = 5.6 %), and the committed file stays ~15 kB."""
FILE = "wang_tiles.npz"
VERSION = 2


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

    @property
    def inherited(self) -> int:
        """``m``: a tile's first ``m`` points are the ones its parent holds in its cell."""
        return self.n_points // self.subdiv ** 2

    def save(self, path: Path) -> None:
        """Write then rename, so a crash never leaves half a tile set."""
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez_compressed(tmp, points=self.points.astype(np.float64),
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


def _placements() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every placement of a tile that can touch tile t in a valid tiling: (owner t, other tile q,
    shift (du, dv)) as three flat arrays (a matching edge colour, or any tile at a corner)."""
    owner, other, shift = [], [], []
    for t in range(TILES):
        cn, ce, cs, cw = tile_colors(t)
        for q in range(TILES):
            qn, qe, qs, qw = tile_colors(q)
            near = [(1.0, 0.0)] * (qw == ce) + [(-1.0, 0.0)] * (qe == cw) \
                + [(0.0, 1.0)] * (qs == cn) + [(0.0, -1.0)] * (qn == cs) \
                + [(du, dv) for du in (-1.0, 1.0) for dv in (-1.0, 1.0)]
            owner += [t] * len(near)
            other += [q] * len(near)
            shift += near
    return np.array(owner), np.array(other), np.array(shift)


def _rank(pools: np.ndarray, count: int, fixed: np.ndarray | None = None) -> np.ndarray:
    """(T, count) pool indices in best-candidate order (Mitchell 1991) over each tile's pool
    ``pools[t]``, all tiles together, rank by rank: rank k of tile t is the unused pool point
    farthest from t's ranks < k and from those of every tile that may touch t (translated next
    to it), so every prefix is well spread across tile edges in any valid tiling.
    ``fixed[t]``: the first ranks, given."""
    n_tiles, size = pools.shape[:2]
    owner, other, shift = _placements()
    chosen = np.zeros((n_tiles, count), dtype=np.int64)
    taken = np.zeros((n_tiles, size), dtype=bool)
    # obstacles[t, :filled[t]]: t's chosen points and, translated, those of the tiles it may touch
    obstacles = np.zeros((n_tiles, count * (1 + int(np.max(np.bincount(owner)))), 2))
    filled = np.zeros(n_tiles, dtype=np.int64)
    by_tile = [np.flatnonzero(other == q) for q in range(n_tiles)]

    def place(q: int, p: np.ndarray) -> None:
        obstacles[q, filled[q]] = p
        filled[q] += 1
        for o, x in zip(owner[by_tile[q]], p + shift[by_tile[q]], strict=True):
            obstacles[o, filled[o]] = x
            filled[o] += 1

    start = 0 if fixed is None else fixed.shape[1]
    if fixed is not None:
        chosen[:, :start] = fixed
        for t in range(n_tiles):
            taken[t, fixed[t]] = True
            for p in pools[t, fixed[t]]:
                place(t, p)
    for k in range(start, count):
        margin = min(1.0, 2.5 / np.sqrt(k + 1.0))  # beyond this a neighbour's point never decides
        for t in range(n_tiles):
            free = np.flatnonzero(~taken[t])
            cand = pools[t, free]
            obs = obstacles[t, :filled[t]]
            obs = obs[np.all((obs > -margin) & (obs < 1 + margin), axis=1)]
            if len(obs) == 0:
                best = int(np.argmin(((cand - 0.5) ** 2).sum(axis=1)))  # the very first: nearest the centre
            else:
                dx, dy = cand[:, 0, None] - obs[None, :, 0], cand[:, 1, None] - obs[None, :, 1]
                best = int(np.argmax((dx * dx + dy * dy).min(axis=1)))
            chosen[t, k] = free[best]
            taken[t, free[best]] = True
            place(t, cand[best])
    return chosen


def _cells(n: int) -> np.ndarray:
    a, b = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    return np.stack([a.ravel(), b.ravel()], axis=1).astype(np.float64)  # cell a n + b: (a, b)


def _first_points(children: np.ndarray, rng: np.random.Generator, spacing: float = FIRST_SPACING,
                  tries: int = 256) -> np.ndarray:
    """(T, 2) rank 0 of every tile. It must be a point of one of its children, whose rank 0 it
    is too: each tile picks a cell, and the points are the fixed point of ``x_t = (cell_t +
    x_child) / n`` (a contraction: 60 steps are exact in float64). The first random pick whose
    points stay off the tile edges and at least ``spacing`` apart in any tiling is kept (else the
    best of ``tries``). Not the farthest apart of all picks: that pulls every first point to its
    tile's centre, a lattice at the lowest density whose partial tiles at a window's edge
    over-count."""
    n = children.shape[1]
    cells = _cells(n)
    owner, other, shift = _placements()
    best, best_d = np.full((TILES, 2), 0.5), -1.0
    for _ in range(tries):
        pick = rng.integers(0, n * n, size=TILES)
        kid = children.reshape(TILES, n * n)[np.arange(TILES), pick]
        x = np.full((TILES, 2), 0.5)
        for _ in range(60):
            x = (cells[pick] + x[kid]) / n
        if np.any((x < 1e-3) | (x > 1 - 1e-3)):
            continue
        d = float(np.sqrt((((x[other] + shift) - x[owner]) ** 2).sum(axis=1)).min())
        if d >= spacing:
            return x
        if d > best_d:
            best, best_d = x, d
    return best


def generate(n_points: int = DEFAULT_POINTS, seed: int = SEED) -> TileSet:
    """The tile set (deterministic for a seed). ``n_points = n^2 m``; a tile's points are exactly
    its children's first ``m`` points scaled into their cells, ranked so that its own first ``m``
    come first. Built rank by rank: rank 0 of each tile is a child's rank 0 (``_first_points``);
    rank k < m of a tile is, of its children's ranks < k (known by then, so no fixed point to
    solve), the one that best spreads (``_rank``); last, each tile's remaining ``(n^2 - 1) m``
    children's points are ranked after its first ``m``."""
    n = SUBDIV
    if n_points % (n * n) or n_points < n * n:
        raise ValueError(f"n_points must be a positive multiple of {n * n}, not {n_points}")
    m = n_points // (n * n)
    rng = np.random.default_rng(seed)
    children = subdivisions(rng)
    kids = children.reshape(TILES, n * n)
    cells = _cells(n)
    first = np.zeros((TILES, m, 2))
    first[:, 0] = _first_points(children, rng)
    rows = np.arange(TILES)[:, None]
    for k in range(1, m):
        pools = ((cells[None, :, None, :] + first[kids, :k]) / n).reshape(TILES, n * n * k, 2)
        pick = _rank(pools, k + 1, fixed=_slots_of(first, pools, k))
        first[:, k] = pools[rows[:, 0], pick[:, k]]
    pools = ((cells[None, :, None, :] + first[kids]) / n).reshape(TILES, n * n * m, 2)
    order = _rank(pools, n_points, fixed=_slots_of(first, pools, m))
    return TileSet(pools[rows, order], children, seed)


def _slots_of(first: np.ndarray, pools: np.ndarray, k: int) -> np.ndarray:
    """(T, k) the pool index of each tile's ranks < k (each is one of its pool's points)."""
    d = ((pools[:, None, :, :] - first[:, :k, None, :]) ** 2).sum(axis=3)  # (T, k, P)
    return np.argmin(d, axis=2)


def package_path() -> Path:
    return Path(str(resources.files("renderers.stipple").joinpath(FILE)))


@lru_cache(maxsize=1)
def default_tiles() -> TileSet:
    """The committed tile set (``tools/make_wang_tiles.py`` writes it)."""
    return TileSet.load(package_path())
