"""GPU iso-surfaces: marching cubes in a geometry shader, transform feedback into a buffer sized
by a count pass, cached until the iso-value or the stride changes (thesis 3.1).

    mesh = extract(ctx, volume.data, volume.affine, iso=0.5, stride=1)   # GpuMesh, cached on ctx
    vertices, normals = mesh.read_back()                                 # (N, 3) float64, world mm

``surface_mesh`` is what renderers call: ``extract`` on a GPU, scikit-image's marching cubes with
a disk cache on a software rasterizer (``cpu``, ``mesh_cache``).
``IsoVolume`` is the same without the content digest, for renderers that keep their volumes;
``reference.reference_mesh`` is the CPU twin the tests hold the shaders to; ``bench`` measures
the stride trade (``touchframe bench render`` and ``bench tradeoffs`` print it).
"""

from renderers.isosurface.extract import (
    STRIDES,
    Extractor,
    GpuMesh,
    IsoVolume,
    cache_memory,
    cached_volumes,
    extract,
    keyed_surface_mesh,
    release_cache,
    surface_mesh,
    trim_cache,
)

__all__ = ["STRIDES", "Extractor", "GpuMesh", "IsoVolume", "cache_memory", "cached_volumes", "extract",
           "keyed_surface_mesh", "release_cache", "surface_mesh", "trim_cache"]
