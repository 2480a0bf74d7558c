"""Hypothesis strategies shared by the index tests (boxes and spheres): small tractograms whose
coordinates sit on a coarse lattice often enough that exact touches (a vertex on a face, a
segment in a face plane, through an edge or a corner) are common, floats in between for the
rest, region centres on the lattice, anywhere, or outside the data, and the grid's cell sizes."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from touchframe.fibers.tractogram import Tractogram

lattice = st.sampled_from([-4.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0])
coord = st.one_of(lattice, st.floats(-5.0, 5.0, allow_nan=False, width=32))
point = st.tuples(coord, coord, coord)
streamline = st.lists(point, min_size=1, max_size=8)
tractograms = st.lists(streamline, min_size=0, max_size=12).map(
    lambda ss: Tractogram.from_arrays([np.array(s, dtype=np.float32) for s in ss]))
centre = st.one_of(st.tuples(lattice, lattice, lattice), point,
                   st.just((50.0, 0.0, 0.0)))  # outside the data
cells = st.sampled_from([None, 0.25, 0.7, 1.0, 3.0, 20.0])
