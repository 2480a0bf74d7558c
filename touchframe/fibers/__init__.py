"""Fiber tractograms and their selection by boxes or spheres.

    tractogram.py  Tractogram: packed float32 points + int64 offsets (nibabel ArraySequence style)
    boxes.py       box corners and the one segment/box predicate (float64, exact, staged)
    spheres.py     sphere (centre, radius) and the one segment/sphere predicate (same rules)
    regions.py     boxes or spheres behind one interface: validated keys, candidate box, test
    select.py      select_bruteforce: every segment in numpy, the reference and the baseline
    grid.py        SegmentGrid: uniform grid, CSR lists per cell of runs (a streamline's points there)
    grid_build.py  the grid's build: two compiled walks over the points (numba, without the GIL)
    grid_query.py  a box or sphere query as one compiled loop over the covered cells' runs
    parallel.py    threads for those compiled loops: how many, an even split, run and wait
    index.py       FiberIndex: lazy grid (or built in the background) + cached per-box answers
    display_subset.py  the display subset of a big tractogram: one stratified order, a budget per image
    display_build.py   that order's build as compiled loops (numba), no whole-file temporaries
    clip.py        clip: the parts of selected streamlines inside or between the boxes
    synth.py       synthetic whole-brain-like tractograms for benchmarks and tests
    bench.py       ``touchframe bench select``
"""

from touchframe.fibers.clip import clip
from touchframe.fibers.index import FiberIndex
from touchframe.fibers.select import select_bruteforce
from touchframe.fibers.tractogram import Tractogram

__all__ = ["FiberIndex", "Tractogram", "clip", "select_bruteforce"]
