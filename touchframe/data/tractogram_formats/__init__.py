"""Tractogram file formats, one module each (``trk``, ``tck``), each with its chunked reader."""
