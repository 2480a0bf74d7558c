"""A .tck chunk's parse as one compiled loop (numba): points copied out, delimiters counted.

Why compiled: the numpy form of the same rules (``finite_rows``, ``count_nonzero``,
``compress``, ``flatnonzero``, ``isnan(...).all``, a ``cumsum`` per chunk) made ~10 passes
over every 12 MB chunk; at 10^7 streamlines (10^9 points) that was most of the first open,
0.3 GB/s against the disk's 0.5 GB/s and the page cache's several. One pass does it: each row
is a point (finite: copied to the output), a delimiter (NaN in all three columns: the points
since the last one are a streamline, empty ones skipped) or a point that is not finite
(counted; the caller refuses the file). The finiteness test is ``finite_rows``'s
(``x - x`` is 0 only for a finite x), so both forms agree row for row.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def parse_rows(rows: np.ndarray, out: np.ndarray, at: int, run: int,
               lengths: np.ndarray) -> tuple[int, int, int, int]:
    """Parse ``rows`` (n, 3) float32: points to ``out[at:]``, streamline lengths to ``lengths``
    (room for n). ``run``: points since the last delimiter, carried across chunks. Returns
    (next ``at``, ``run``, lengths written, points not finite)."""
    n_lengths = 0
    bad = 0
    for i in range(rows.shape[0]):
        x, y, z = rows[i, 0], rows[i, 1], rows[i, 2]
        if (x - x) + (y - y) + (z - z) == 0:
            out[at, 0] = x
            out[at, 1] = y
            out[at, 2] = z
            at += 1
            run += 1
        elif x != x and y != y and z != z:
            if run > 0:
                lengths[n_lengths] = run
                n_lengths += 1
            run = 0
        else:
            bad += 1
    return at, run, n_lengths, bad
