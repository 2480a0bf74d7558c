"""Renderers: the ``renderers.base.Renderer`` contract and its moderngl implementations.

The core (``touchframe``) never imports this package: it finds a renderer by name through the
entry point group ``touchframe.renderers`` (``registry``). What is here:

- the contract and its inputs: ``base`` (``Renderer``, ``RenderScene``, ``FrameState``),
  ``scene_inputs`` (a ``SceneSpec`` -> ``RenderScene``), ``view`` (camera -> matrices), ``registry``;
- the renderers: ``illustrative`` (pen and ink: G-buffer, SSAO, hatching, stipples, fiber
  halos) and ``shaded`` (plain lit surfaces, the proof that the contract is swappable);
- what they share: ``gl`` (the context and the render targets), ``shaders`` and ``glsl/`` (the
  programs), ``passes`` (which passes a scene needs), ``surfaces``, ``fiber_draws``,
  ``isosurface`` (GPU marching cubes), ``stipple`` (Wang-tile stipples), ``overlay`` (gesture hints);
- around a frame: ``frame`` (offscreen, supersampled, tiled), ``anaglyph``, ``png``, ``render_job``
  (the one render function: request in, PNG out), ``render_cli`` (``touchframe render``), ``batch``
  (``touchframe batch``: a cohort, one ``render_job`` task per subject on Dask);
- measurement: only the hook, each renderer's ``observer`` (``touchframe.instrument``); the
  benches and their fenced clocks are ``touchframe.commands.bench``'s.
"""
