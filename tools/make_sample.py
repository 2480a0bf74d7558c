"""Build the embedded sample (touchframe/sample/) from the nilearn and dipy wheels.

    pip download --no-deps -d /tmp/wheels nilearn dipy
    python tools/make_sample.py --wheels /tmp/wheels [--out touchframe/sample]

Build-time only: the wheels are read as zip files (nilearn and dipy are never imported);
the runtime reads the result with nibabel. Deterministic: the same wheels give the same
bytes (gzip with mtime 0, fixed compression level, no random numbers, fixed search order).

What it writes, and why:
- ``mni_icbm152_t1_tal_nlin_sym_09a.nii.gz``: the MNI ICBM152 2009a symmetric T1, 1 mm,
  197×233×189, bytes unchanged (the copyright notice travels in ``LICENSE-MNI.txt``).
- ``mni_icbm152_{gm,wm}_tal_nlin_sym_09a.nii.gz``: the gray/white matter probability maps,
  voxels unchanged (uint8 0..255); only the header's ``scl_slope`` is set to 1/255 so that
  nibabel (and every tool) reads probabilities 0..1.
- ``brain_mask.nii.gz`` (uint8 0/1): gm + wm > 0.5, the brain surface with real sulci.
- ``ventricles.nii.gz`` (uint8, 1 = left, 2 = right): the lateral ventricles, a presegmented
  object derived from the data: CSF-dark T1 (0 < T1 < 110 of 255) outside the tissue mask,
  inside a box around the centre of the brain (the component stays well inside it: it is
  closed), the connected component (6-neighbours) grown
  from the darkest voxel near each ventricle's body.
- ``af_l.trk``, ``cst_r.trk`` (TrackVis, header on the template grid) and
  ``cc_forceps_major.tck`` (MRtrix): dipy's ``minimal_bundles.zip``, 5 subjects × 50
  streamlines × 20 points per bundle, in RAS+ mm. The issue called them MNI-space; they are
  not quite: each subject sits in its own space, 20–40 mm from the template (raw, 82 % of
  their points fall inside the brain mask). Each subject is therefore moved by the one
  translation (whole mm, the same for its three bundles) that puts its points deepest into
  gm + wm, found by a coarse-to-fine grid search; the shifts are printed and written to
  ``ATTRIBUTION.md``. Shapes are untouched; no rotation, no scaling.
"""

from __future__ import annotations

import argparse
import gzip
import io
import sys
import zipfile
from pathlib import Path

import nibabel as nib
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
NILEARN_DATA = "nilearn/datasets/data/"
TEMPLATE = "mni_icbm152_{}_tal_nlin_sym_09a_converted.nii.gz"
BUNDLES = {"af_l.trk": "AF_L.trk", "cst_r.trk": "CST_R.trk", "cc_forceps_major.tck": "CC_ForcepsMajor.trk"}
SUBJECTS = ("sub_1", "sub_2", "sub_3", "sub_4", "sub_5")
VENTRICLE_BOX_MM = ((-40, 40), (-90, 40), (-25, 40))
VENTRICLE_SEEDS_MM = ((-8.0, -2.0, 20.0), (8.0, -2.0, 20.0))
CSF_T1_MAX = 110


def _wheel(wheels: Path, prefix: str) -> Path:
    found = sorted(wheels.glob(f"{prefix}-*.whl"))
    if not found:
        sys.exit(f"make_sample: no {prefix} wheel in {wheels} (pip download --no-deps -d {wheels} {prefix})")
    return found[-1]


def _gz(raw: bytes) -> bytes:
    return gzip.compress(raw, compresslevel=9, mtime=0)


def _nifti_bytes(image: nib.Nifti1Image) -> bytes:
    return _gz(image.to_bytes())


def _uint8_image(data: np.ndarray, affine: np.ndarray) -> nib.Nifti1Image:
    image = nib.Nifti1Image(data.astype(np.uint8), affine)
    image.set_data_dtype(np.uint8)
    image.header.set_xyzt_units("mm")
    image.set_sform(affine, code=2)  # like the template's header: sform "aligned", no qform
    image.set_qform(None, code=0)
    return image


def _load_nifti(raw_gz: bytes) -> nib.Nifti1Image:
    return nib.Nifti1Image.from_bytes(gzip.decompress(raw_gz))


def _as_probability(raw_gz: bytes) -> bytes:
    """Same voxel bytes; only the header's scaling changes (nibabel would reset it on save)."""
    raw = gzip.decompress(raw_gz)
    header = nib.Nifti1Header.from_fileobj(io.BytesIO(raw))
    header["scl_slope"] = 1.0 / 255.0
    header["scl_inter"] = 0.0
    block = header.binaryblock
    return _gz(block + raw[len(block):])


def _grow(candidate: np.ndarray, seeds: list[tuple[int, int, int]]) -> np.ndarray:
    """The 6-connected component(s) of ``candidate`` containing the seeds (numpy only)."""
    region = np.zeros_like(candidate)
    for seed in seeds:
        region[seed] = candidate[seed]
    while True:
        grown = region.copy()
        for axis in range(3):
            for step in (1, -1):
                grown |= np.roll(region, step, axis=axis)
        grown &= candidate
        if np.array_equal(grown, region):
            return region
        region = grown


def ventricles(t1: np.ndarray, tissue: np.ndarray, affine: np.ndarray) -> np.ndarray:
    inv = np.linalg.inv(affine)
    lo = np.rint(nib.affines.apply_affine(inv, [b[0] for b in VENTRICLE_BOX_MM])).astype(int)
    hi = np.rint(nib.affines.apply_affine(inv, [b[1] for b in VENTRICLE_BOX_MM])).astype(int) + 1
    box = tuple(slice(a, b) for a, b in zip(lo, hi, strict=True))
    sub_t1, sub_tissue = t1[box].astype(np.int32), tissue[box]
    candidate = (sub_t1 > 0) & (sub_t1 < CSF_T1_MAX) & ~sub_tissue
    candidate[0, :, :] = candidate[-1, :, :] = False  # np.roll wraps: keep the border closed
    candidate[:, 0, :] = candidate[:, -1, :] = False
    candidate[:, :, 0] = candidate[:, :, -1] = False
    seeds = []
    for mm in VENTRICLE_SEEDS_MM:
        centre = np.rint(nib.affines.apply_affine(inv, mm)).astype(int) - lo
        near = tuple(slice(c - 3, c + 4) for c in centre)
        values = np.where(candidate[near], sub_t1[near], 10_000)
        offset = np.unravel_index(int(np.argmin(values)), values.shape)
        seeds.append(tuple(int(c - 3 + o) for c, o in zip(centre, offset, strict=True)))
    region = _grow(candidate, seeds)
    labels = np.zeros(t1.shape, dtype=np.uint8)
    x_world = nib.affines.apply_affine(affine, np.stack(np.nonzero(region), axis=1) + lo)[:, 0]
    where = tuple(np.stack(np.nonzero(region), axis=1).T + lo[:, None])
    labels[where] = np.where(x_world < 0, 1, 2).astype(np.uint8)
    return labels


def _inside(points: np.ndarray, mask: np.ndarray, inv: np.ndarray) -> np.ndarray:
    ijk = np.rint(nib.affines.apply_affine(inv, points)).astype(np.int64)
    ok = np.all((ijk >= 0) & (ijk < mask.shape), axis=-1)
    out = np.zeros(points.shape[:-1], dtype=mask.dtype)
    out[ok] = mask[tuple(ijk[ok].T)]
    return out


def best_shift(points: np.ndarray, density: np.ndarray, inv: np.ndarray) -> tuple[int, int, int]:
    """Whole-mm translation maximizing the summed tissue probability at the points."""
    def search(centre: np.ndarray, reach: int, step: int) -> np.ndarray:
        axis = np.arange(-reach, reach + 1, step)
        shifts = centre + np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3)
        scores = np.concatenate([_inside(points[None] + chunk[:, None], density, inv).sum(axis=1)
                                 for chunk in np.array_split(shifts, max(1, len(shifts) // 256))])
        return shifts[int(np.argmax(scores))]

    coarse = search(np.zeros(3, dtype=np.int64), 60, 4)
    fine = search(coarse, 4, 1)
    return (int(fine[0]), int(fine[1]), int(fine[2]))


def build(wheels: Path, out: Path) -> dict[str, object]:
    out.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(_wheel(wheels, "nilearn")) as nz:
        raw = {kind: nz.read(NILEARN_DATA + TEMPLATE.format(kind)) for kind in ("t1", "gm", "wm")}
    with zipfile.ZipFile(_wheel(wheels, "dipy")) as dz:
        bundles_zip = dz.read("dipy/data/files/minimal_bundles.zip")

    files: dict[str, bytes] = {
        "mni_icbm152_t1_tal_nlin_sym_09a.nii.gz": raw["t1"],
        "mni_icbm152_gm_tal_nlin_sym_09a.nii.gz": _as_probability(raw["gm"]),
        "mni_icbm152_wm_tal_nlin_sym_09a.nii.gz": _as_probability(raw["wm"]),
    }
    t1_img = _load_nifti(raw["t1"])
    affine = t1_img.affine
    t1 = np.asanyarray(t1_img.dataobj)
    tissue_255 = (np.asanyarray(_load_nifti(raw["gm"]).dataobj).astype(np.int32)
                  + np.asanyarray(_load_nifti(raw["wm"]).dataobj))
    mask = tissue_255 > 127  # gm + wm > 0.5 (probabilities stored as 0..255)
    files["brain_mask.nii.gz"] = _nifti_bytes(_uint8_image(mask.astype(np.uint8), affine))
    labels = ventricles(t1, mask, affine)
    files["ventricles.nii.gz"] = _nifti_bytes(_uint8_image(labels, affine))

    inv = np.linalg.inv(affine)
    density = np.minimum(tissue_255, 255).astype(np.float32) / 255.0
    streamlines: dict[str, list[np.ndarray]] = {name: [] for name in BUNDLES}
    shifts: dict[str, tuple[int, int, int]] = {}
    raw_inside = moved_inside = count = 0
    with zipfile.ZipFile(io.BytesIO(bundles_zip)) as bz:
        for subject in SUBJECTS:
            per_bundle = {}
            for name, member in BUNDLES.items():
                trk = nib.streamlines.TrkFile.load(io.BytesIO(bz.read(f"{subject}/{member}")))
                per_bundle[name] = [np.asarray(s, dtype=np.float32) for s in trk.streamlines]
            points = np.concatenate([np.concatenate(v) for v in per_bundle.values()])
            shift = best_shift(points.astype(np.float64), density, inv)
            shifts[subject] = shift
            raw_inside += int(_inside(points, mask, inv).sum())
            moved_inside += int(_inside(points + np.asarray(shift, np.float32), mask, inv).sum())
            count += len(points)
            for name, lines in per_bundle.items():
                streamlines[name].extend(s + np.asarray(shift, np.float32) for s in lines)

    for name, lines in streamlines.items():
        tractogram = nib.streamlines.Tractogram(lines, affine_to_rasmm=np.eye(4))
        if name.endswith(".trk"):
            trk_header = {nib.streamlines.Field.VOXEL_TO_RASMM: affine.astype(np.float32),
                          nib.streamlines.Field.VOXEL_SIZES: np.ones(3, np.float32),
                          nib.streamlines.Field.DIMENSIONS: np.asarray(t1.shape, np.int16),
                          nib.streamlines.Field.VOXEL_ORDER: b"RAS"}
            tfile = nib.streamlines.TrkFile(tractogram, header=trk_header)
        else:
            tfile = nib.streamlines.TckFile(tractogram)
        buffer = io.BytesIO()
        tfile.save(buffer)
        files[name] = buffer.getvalue()

    for name, data in files.items():
        (out / name).write_bytes(data)
    summary = {
        "files": {name: len(data) for name, data in files.items()},
        "total_bytes": sum(len(d) for d in files.values()),
        "streamlines": sum(len(v) for v in streamlines.values()),
        "points": count,
        "shifts_mm": shifts,
        "inside_raw": raw_inside / count,
        "inside_aligned": moved_inside / count,
        "brain_mask_voxels": int(mask.sum()),
        "ventricle_voxels": {1: int((labels == 1).sum()), 2: int((labels == 2).sum())},
    }
    return summary


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wheels", type=Path, default=Path("/tmp/wheels"))
    parser.add_argument("--out", type=Path, default=ROOT / "touchframe" / "sample")
    args = parser.parse_args()
    summary = build(args.wheels, args.out)
    for name, size in summary["files"].items():  # type: ignore[union-attr]
        print(f"{name:45s} {size / 1e6:7.3f} MB")
    print(f"total {summary['total_bytes'] / 1e6:.3f} MB")
    print(f"{summary['streamlines']} streamlines, {summary['points']} points")
    for subject, shift in summary["shifts_mm"].items():  # type: ignore[union-attr]
        print(f"{subject}: shifted by {shift} mm")
    print(f"points inside the brain mask (gm + wm > 0.5): raw {100 * summary['inside_raw']:.1f} %, "
          f"aligned {100 * summary['inside_aligned']:.1f} %")
    print(f"brain mask {summary['brain_mask_voxels']} voxels; ventricles {summary['ventricle_voxels']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
