"""Renderers: the ``renderers.base.Renderer`` contract and its moderngl implementations.

The core (``touchframe``) never imports this package: the application layer
(``touchframe.commands``) finds a renderer by name through the entry point group
``touchframe.renderers`` (``registry``) and turns a scene into a ``RenderScene``
(``touchframe.commands.scene_inputs``). What is here:

- the contract: ``base`` (``Renderer``, ``RenderScene``, ``FrameState``), ``view`` (camera ->
  matrices), ``registry``;
- the renderers: ``illustrative`` (pen and ink: G-buffer, SSAO, hatching, stipples, fiber
  halos) and ``shaded`` (plain lit surfaces, the proof that the contract is swappable);
- what they share: ``gl`` (the context and the render targets), ``shaders`` and ``glsl/`` (the
  programs), ``passes`` (which passes a scene needs), ``surfaces``, ``fiber_draws``,
  ``isosurface`` (GPU marching cubes), ``stipple`` (Wang-tile stipples), ``overlay`` (gesture hints);
- around a frame: ``frame`` (offscreen, supersampled, tiled), ``anaglyph``, ``png``,
  ``voxel_cache`` and the meshes' disk cache;
- measurement: only the hook, each renderer's ``observer`` (``touchframe.instrument``); the
  benches and their fenced clocks are ``touchframe.commands.bench``'s, and the commands that
  drive the renderers (``touchframe render``, ``batch``) are ``touchframe.commands``'.
"""
