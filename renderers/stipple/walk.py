"""The per-frame walk of the tile hierarchy on the CPU: which stipples a slice gets this frame.

Why on the CPU and per frame: the number of dots follows the slice's area on the screen, which
changes with every zoom, turn and plane drag; the walk touches only the tiles in the view
frustum (a few hundred at 880x720), so it costs well under a millisecond to a few ms (measured
in ``touchframe.commands.bench.stipple_trade``) and the GPU gets just the dots it draws.

Density on paper: a tile of the set whose projected area is ``a`` render px keeps its points of
rank < ``round(density * a)``. When that exceeds the tile's points (and ``depth`` allows), the
tile is replaced by its ``n x n`` children, each with a ninth of the area. The projected area
is the tile's exact screen quadrilateral, so perspective and the slice's tilt are included:
count per unit of screen area is ``density`` wherever the slice is, at every zoom. Below the
root a tile keeps at least its first ``m = N / 9`` points, the very dots its parent showed in
its cell (the tile set is nested, see ``tiles``), so a subdivision switch keeps every dot and
zooming in only adds dots.

The plane is covered by root tiles of ``ROOT_MM`` a side on a lattice fixed in world
coordinates (u, v are the slice's two in-plane world axes), so dots stay where they are on the
paper of the slice while it moves along its axis; the root lattice's edge colours come from an
integer hash of the edge's lattice position and the slice axis (aperiodic, deterministic).

Stereo: the projected areas, hence every level and count, come from one view (``mvp``: the
renderer passes the cyclopean one), and each eye only culls with its own frustum (``cull``), so
the two eyes of an anaglyph show the same dots at the same surface points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from renderers.stipple.tiles import TileSet, tile_index

ROOT_MM = 64.0
"""Root tile side in mm: a few root tiles cover a brain slice; the zoom decides the depth."""
DEFAULT_DEPTH = 6
"""Levels below the root: 9^6 times the root's density, beyond any zoom of the app (1/3^6 of
64 mm = 0.09 mm tiles)."""


@dataclass(frozen=True)
class Face:
    """A slice face: the rectangle ``origin + u U + v V``, u in ``u_range``, v in ``v_range`` (mm);
    ``slice_id`` 1..3 (x, y, z slice), ``axis`` the slice's axis (for the root lattice hash)."""

    origin: tuple[float, float, float]
    u_axis: tuple[float, float, float]
    v_axis: tuple[float, float, float]
    u_range: tuple[float, float]
    v_range: tuple[float, float]
    slice_id: int
    axis: int


def _bits(a: np.ndarray, b: np.ndarray, salt: int) -> np.ndarray:
    """One pseudo-random bit per integer pair (splitmix64 of the pair and a salt)."""
    x = (a.astype(np.int64).astype(np.uint64) * np.uint64(0x9E3779B97F4A7C15)
         ^ b.astype(np.int64).astype(np.uint64) * np.uint64(0xC2B2AE3D27D4EB4F)
         ^ np.uint64(salt) * np.uint64(0x165667B19E3779F9))
    x ^= x >> np.uint64(30)
    x *= np.uint64(0xBF58476D1CE4E5B9)
    x ^= x >> np.uint64(27)
    x *= np.uint64(0x94D049BB133111EB)
    x ^= x >> np.uint64(31)
    return (x >> np.uint64(17) & np.uint64(1)).astype(np.int64)


def root_tiles(i: np.ndarray, j: np.ndarray, axis: int) -> np.ndarray:
    """Tile index of root cell (i, j): its edges' colours hashed from their lattice positions,
    so neighbouring cells agree on the edge they share."""
    south = _bits(i, j, 2 * axis)
    north = _bits(i, j + 1, 2 * axis)
    west = _bits(i, j, 2 * axis + 1)
    east = _bits(i + 1, j, 2 * axis + 1)
    return tile_index(north, east, south, west)


@dataclass
class WalkStats:
    """What one walk did: tiles visited, culled, emitted; the deepest level reached; saturated
    tiles (wanted more points than ``depth`` allows)."""

    visited: int = 0
    culled: int = 0
    emitted: int = 0
    deepest: int = 0
    saturated: int = 0


def walk_face(tiles: TileSet, face: Face, mvp: np.ndarray, size: tuple[int, int], density: float,
              depth: int = DEFAULT_DEPTH, stats: WalkStats | None = None,
              cull: np.ndarray | None = None, ranks: bool = False) -> np.ndarray:
    """(M, 3) world positions (float64) of the stipples of ``face`` in the view ``mvp`` at
    ``size`` render px, ``density`` dots per render px^2. ``cull``: the frustum (an mvp of the
    same size) that drops tiles, when it is not ``mvp``'s: a stereo eye's, while ``mvp`` is
    the cyclopean view that decides every tile's level and dots, so both eyes keep the same
    dots (a tile outside one eye's frustum shows that eye none of them anyway).

    ``ranks``: (M, 4), the fourth column each dot's rank among the dots its tile keeps, as a
    fraction ``(rank + 0.5) / kept`` in (0, 1). Keeping only the dots whose fraction is below
    a tone ``t`` keeps a ranked prefix of every tile, itself well spread (``tiles``): blue
    noise at ``t`` times the density, which is how an intensity sets the density locally
    (``renderers.illustrative.slices``, the anatomy on the cuts)."""
    stats = stats if stats is not None else WalkStats()
    (u0, u1), (v0, v1) = face.u_range, face.v_range
    if u1 <= u0 or v1 <= v0 or density <= 0:
        return np.zeros((0, 4 if ranks else 3))
    origin, uu, vv = (np.asarray(x, np.float64) for x in (face.origin, face.u_axis, face.v_axis))
    ii, jj = np.meshgrid(np.arange(np.floor(u0 / ROOT_MM), np.ceil(u1 / ROOT_MM)),
                         np.arange(np.floor(v0 / ROOT_MM), np.ceil(v1 / ROOT_MM)), indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    kind = root_tiles(ii.astype(np.int64), jj.astype(np.int64), face.axis)
    tu, tv = ii * ROOT_MM, jj * ROOT_MM  # tile corner, mm in the plane
    n_points, n, inherited = tiles.n_points, tiles.subdiv, tiles.inherited
    w, h = size
    corner = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    out = []
    side = ROOT_MM
    for level in range(depth + 1):
        if len(kind) == 0:
            break
        stats.visited += len(kind)
        stats.deepest = max(stats.deepest, level)
        cu = tu[:, None] + corner[None, :, 0] * side
        cv = tv[:, None] + corner[None, :, 1] * side
        inside = (cu.max(axis=1) > u0) & (cu.min(axis=1) < u1) & (cv.max(axis=1) > v0) & (cv.min(axis=1) < v1)
        world = origin + cu[..., None] * uu + cv[..., None] * vv                    # (T, 4, 3)
        homogeneous = np.concatenate([world, np.ones((*world.shape[:2], 1))], axis=2)
        clip = homogeneous @ mvp.T                                                  # (T, 4, 4)
        cw = clip[..., 3]
        seen = clip if cull is None else homogeneous @ np.asarray(cull, np.float64).T
        sw = seen[..., 3]
        for c in range(3):
            inside &= ~np.all(seen[..., c] > sw, axis=1) & ~np.all(seen[..., c] < -sw, axis=1)
        stats.culled += int(np.count_nonzero(~inside))
        kind, tu, tv, clip, cw = kind[inside], tu[inside], tv[inside], clip[inside], cw[inside]
        px = (clip[..., 0] / cw + 1.0) * 0.5 * w
        py = (clip[..., 1] / cw + 1.0) * 0.5 * h
        area = 0.5 * np.abs(np.sum(px * np.roll(py, -1, axis=1) - np.roll(px, -1, axis=1) * py, axis=1))
        need = density * area
        deeper = need > n_points
        if level == depth:
            stats.saturated += int(np.count_nonzero(deeper))
            deeper[:] = False
        # below the root a tile keeps at least what its parent showed in it: its first points
        keep = np.clip(np.floor(need[~deeper] + 0.5), inherited if level else 0, n_points).astype(np.int64)
        if len(keep):
            pts = tiles.points[kind[~deeper]]                                     # (E, N, 2)
            ranks_of = np.arange(n_points)[None, :] < keep[:, None]
            pu = (tu[~deeper, None] + pts[..., 0] * side)[ranks_of]
            pv = (tv[~deeper, None] + pts[..., 1] * side)[ranks_of]
            ok = (pu >= u0) & (pu <= u1) & (pv >= v0) & (pv <= v1)
            world = origin + pu[ok, None] * uu + pv[ok, None] * vv
            if ranks:
                fraction = ((np.arange(n_points)[None, :] + 0.5) / np.maximum(keep, 1)[:, None])[ranks_of]
                world = np.hstack([world, fraction[ok, None]])
            out.append(world)
            stats.emitted += int(np.count_nonzero(keep))
        # children of the tiles that need more points than they hold
        child = side / n
        kids = tiles.children[kind[deeper]]                                      # (D, n, n)
        a, b = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        tu = (tu[deeper, None, None] + a[None] * child).ravel()
        tv = (tv[deeper, None, None] + b[None] * child).ravel()
        kind = kids.ravel()
        side = child
    return np.concatenate(out) if out else np.zeros((0, 4 if ranks else 3))


def walk(tiles: TileSet, faces: list[Face], mvp: np.ndarray, size: tuple[int, int], density: float,
         depth: int = DEFAULT_DEPTH, stats: WalkStats | None = None,
         cull: np.ndarray | None = None, ranks: bool = False) -> np.ndarray:
    """(M, 4) float32 instances for the GPU: world xyz and the slice id of each stipple
    (``cull``: see ``walk_face``); ``ranks``: (M, 5), the rank fraction (``walk_face``) last."""
    parts = []
    for face in faces:
        p = walk_face(tiles, face, mvp, size, density, depth, stats, cull, ranks)
        parts.append(np.hstack([p[:, :3], np.full((len(p), 1), float(face.slice_id)), p[:, 3:]]))
    return np.concatenate(parts).astype(np.float32) if parts else np.zeros((0, 5 if ranks else 4), np.float32)
