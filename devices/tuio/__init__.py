"""TUIO over UDP: ``transport`` (the ``tuio://`` listener, see its docstring) and ``encode`` (what
a tracker sends, built with python-osc, for the tests and the flood bench)."""

from .transport import (
    DEFAULT_BIND,
    DEFAULT_PORT,
    TuioConfig,
    TuioStats,
    TuioTransport,
    open_tuio,
    parse_allow,
    parse_spec,
)

__all__ = ["DEFAULT_BIND", "DEFAULT_PORT", "TuioConfig", "TuioStats", "TuioTransport", "open_tuio",
           "parse_allow", "parse_spec"]
