"""``touchframe cache …``: what the on-disk caches hold (meshes, packed tractograms), and clearing them."""
