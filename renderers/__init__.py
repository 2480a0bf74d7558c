"""Renderers: the ``renderers.base.Renderer`` contract and its moderngl implementations.

Empty until the renderer issue lands; the package exists now because the distribution's
layout (DESIGN.md) is fixed and the core must never import it directly.
"""
