"""Scene surfaces as GPU mesh buffers: the one place both renderers turn a ``VolumeSurface``
(iso-surface of a volume) or a ``TriangleMesh`` into something to draw."""

from __future__ import annotations

from renderers.base import (
    MeshBuffer,
    RendererError,
    SimpleMeshBuffer,
    SourcedVolumeSurface,
    TriangleMesh,
    VolumeSurface,
    as_mesh_buffer,
    upload_mesh,
)
from renderers.gl import GLContext


def extract_surface(gl: GLContext, surface: VolumeSurface) -> SimpleMeshBuffer:
    """The iso-surface of ``surface`` as a ``MeshBuffer``, from ``renderers.isosurface``; a
    ``SourcedVolumeSurface`` found in the mesh cache by its key makes no voxels."""
    try:
        from renderers.isosurface import keyed_surface_mesh  # CPU + disk cache on llvmpipe
    except ImportError as exc:
        raise RendererError(f"surface {surface.name!r}: iso-surface extraction is not available "
                            f"({exc})") from None
    key = surface.source_key if isinstance(surface, SourcedVolumeSurface) else None
    return as_mesh_buffer(keyed_surface_mesh(gl.ctx, key, lambda: (surface.data, surface.affine),
                                             surface.iso, surface.stride))


def surface_buffer(gl: GLContext, surface: VolumeSurface | TriangleMesh,
                   warnings: list[str]) -> MeshBuffer | None:
    """The surface's vertex buffer, or None (with a warning) when there is nothing to draw."""
    if isinstance(surface, TriangleMesh):
        buffer = upload_mesh(gl.ctx, surface.vertices, surface.normals)
    else:
        try:
            buffer = extract_surface(gl, surface)
        except RendererError as exc:
            warnings.append(str(exc))
            return None
    if buffer.vertex_count == 0:
        warnings.append(f"surface {surface.name!r} is empty (nothing at the iso-value)")
        if buffer.owned:
            buffer.vbo.release()
        return None
    return buffer
