"""The embedded sample scene: MNI ICBM152 2009a symmetric anatomy and DIPY fiber bundles.

Data files only (package data); ``touchframe.data.from_toml.load_scene("sample")`` reads
``sample.toml`` here. Built by ``tools/make_sample.py``; licences in ``LICENSE-MNI.txt`` and
``LICENSE-DIPY.txt``, provenance in ``ATTRIBUTION.md``.
"""
