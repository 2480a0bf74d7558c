"""An iso-value for a continuous volume that names none: Otsu's threshold of its histogram.

Why Otsu: a T1 (or any scan of a head) is, to a first approximation, two populations, dark
background/CSF and bright tissue; Otsu's threshold (the one that maximizes the variance
between the two classes of the 256-bin histogram) lands between them whatever the scanner's
scale (0..255, 0..4095, 0..30000), where a fixed number renders a box or nothing.

Measured (tools run by hand, numbers in the report of the files-on-the-command-line work):
on the sample's MNI ICBM152 T1 (0..255) Otsu gives 89.2; the filled surface matches the
sample's brain mask (gm + wm > 0.5) with Dice 0.965, against 0.972 for the hand-chosen 100 of
``sample.toml`` and 0.957 for Li's minimum cross-entropy (16.9). On nibabel's
``anatomical.nii`` (int16, -610..30393) it gives 7565, above which 68 % of that crop lies.
Otsu of the voxels above a first Otsu (the "brain only" variant) gave 178 on the MNI T1, Dice
0.715: worse. So plain Otsu, computed in float64 on all finite voxels.
"""

from __future__ import annotations

import numpy as np

BINS = 256


def otsu_threshold(data: np.ndarray, bins: int = BINS) -> float:
    """Otsu's threshold of ``data`` (any shape; NaN/inf ignored): the bin centre that
    maximizes the between-class variance. A constant volume returns its value."""
    values = np.asarray(data, dtype=np.float64).ravel()
    values = values[np.isfinite(values)]
    if values.size == 0:
        return 0.0
    lo, hi = float(values.min()), float(values.max())
    if hi <= lo:
        return lo
    counts, edges = np.histogram(values, bins=bins, range=(lo, hi))
    centres = 0.5 * (edges[:-1] + edges[1:])
    weight = counts.astype(np.float64)
    w0 = np.cumsum(weight)  # class below (bins 0..i)
    w1 = w0[-1] - w0
    m0 = np.cumsum(weight * centres)
    mean0 = np.divide(m0, w0, out=np.zeros_like(m0), where=w0 > 0)
    mean1 = np.divide(m0[-1] - m0, w1, out=np.zeros_like(m0), where=w1 > 0)
    between = w0 * w1 * (mean0 - mean1) ** 2
    return float(centres[int(np.argmax(between[:-1]))])


BOX_SHARE = 0.95
"""An iso-value below this share of the voxels draws the grid's box, not an anatomy."""


def iso_problem(data: np.ndarray, iso: float) -> str | None:
    """Why an iso-value given by the scene will not show an anatomy (None: it may): above every
    voxel (nothing drawn), or below nearly all of them (the volume's box, e.g. ``iso = 150`` on a
    T1 scaled 0..30000); the message names Otsu's value instead."""
    values = np.asarray(data)
    if values.size == 0:
        return None
    above = float(np.count_nonzero(values > iso)) / values.size
    if above == 0.0:
        return f"iso {iso:g} lies above every voxel (max {float(values.max()):g}): nothing is drawn; " \
               f"Otsu's threshold would be {otsu_threshold(values):.4g} (leave iso out to use it)"
    if above > BOX_SHARE:
        return f"iso {iso:g} lies below {100 * above:.0f} % of the voxels: the surface is the volume's " \
               f"box; Otsu's threshold would be {otsu_threshold(values):.4g} (leave iso out to use it)"
    return None
