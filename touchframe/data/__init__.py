"""Loading the user's data: NIfTI volumes, tractograms, and the TOML scene that names them.

Everything here is lazy: opening a file reads its header (to check it and to know its size
and place in world space); the voxels or the streamline points are read only when first
asked for. World space is RAS+ millimetres throughout, as nibabel defines it.

Modules, one job each: ``errors`` (the one error type), ``volumes`` (NIfTI-1/2),
``tractograms`` (.trk, .tck, optional .trx), ``scene_file`` (the TOML scene and the embedded
``sample``), ``scene_cli`` (``touchframe scene check``).
"""

from touchframe.data.errors import DataError

__all__ = ["DataError"]
