"""The named views' names, stdlib only, for the command lines' ``--view`` choices.

``touchframe.view_framing`` (numpy, scipy) defines what each view is; its ``VIEWS`` is this tuple
(a test checks), so ``touchframe --help`` builds without importing numpy.
"""

VIEWS = ("top", "bottom", "left", "right", "front", "back", "oblique")
FILES_VIEW = "oblique"
"""The view a scene of data files starts from (render and explore alike)."""
