"""The ``[style]`` keys a command line may override, and their values; stdlib only, for the
``--fibers`` and ``--clip`` choices (``touchframe.data.scene_args``), so ``touchframe --help``
builds without importing numpy.
"""

FIBER_MODES = ("lines", "endpoints", "both")
"""``[style] fibers`` (and a tractogram's ``fibers``): the streamlines as lines, only their end
points as dots on the context surface, or both."""
CLIP_MODES = ("none", "inside", "between")
"""``[style] clip`` (``touchframe.fibers.clip``): a selected fiber whole, only its points inside
the selection regions, or its stretch between the first and the last of them."""
OVERRIDES = {"fibers": FIBER_MODES, "clip": CLIP_MODES}
"""Style key -> its values, for the keys ``--KEY`` sets on render, batch, explore (and the API)."""


def override_problem(key: str, value: object) -> str | None:
    """Why ``value`` is no value of the overridable style key ``key`` (one line), or None."""
    allowed = OVERRIDES.get(key)
    if allowed is None:
        return f"--{key}: not a style key that can be overridden (known: {', '.join(OVERRIDES)})"
    if value not in allowed:
        return f"--{key} must be one of {', '.join(allowed)}, got {value!r}"
    return None
