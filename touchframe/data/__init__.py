"""Loading the user's data: volumes, surfaces, tractograms, and the scene that names them.

Everything here is lazy: opening a file reads its header (to check it and to know its size
and place in world space); the voxels, vertices or streamline points are read only when first
asked for. World space is RAS+ millimetres throughout, as nibabel defines it.

Modules, one job each, in the order the data flows:

- what the user names: ``scene_args`` (the command line's scene items, ``--labels``, ``--view``),
  ``from_files`` (data files and FreeSurfer subject folders -> a scene), ``from_toml`` (the
  TOML scene and the embedded ``sample``), ``spec`` (``SceneSpec``, what both end in) and
  ``scene_caches`` (what a scene has opened), ``to_toml`` (a ``SceneSpec`` written back as TOML:
  ``scene new``); the commands themselves are ``touchframe.commands.scene.check`` / ``new``;
- the files: ``volumes`` (NIfTI-1/2, MGH/MGZ), ``mesh_files`` (FreeSurfer geometry, GIfTI),
  ``tractogram_files`` (any tractogram file as a ``Tractogram``) over ``tractogram_formats``
  (one module per format, .trk, .tck, .trx, and the registry that tells them apart);
- what the scene derives: ``iso`` (Otsu's iso-value), ``freesurfer_lut`` (labels by name),
  ``smooth`` (label masks before marching cubes), ``voxelize`` (closed surfaces as the volume
  the planes cut), ``shown`` (what is shown, for framing);
- ``errors``: the one error type and the one-line warnings.
"""

from touchframe.data.errors import DataError

__all__ = ["DataError"]
