"""Exceptions of fmu-ctrl: one family, each class also a built-in error."""


class FmuCtrlError(Exception):
    """Base class of every error raised by fmu-ctrl."""


class BuildError(FmuCtrlError, RuntimeError):
    """The built-in plant FMU could not be built (no compiler, compile error, bad sources)."""
