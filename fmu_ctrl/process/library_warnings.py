"""Warnings of the numerical libraries (numpy, scipy, ...) as fmu-ctrl's own one-line messages.

Python prints a library's warning with the path and line of the code that
triggered it (``/.../continuous.py:328: UserWarning: At least one element of
`rtol` is too small...``), a form that is neither fmu-ctrl's ``fmu-ctrl:
warning: ...`` line nor one line.  :func:`library_warning_text` turns such a
warning into the text of one: its message on one line, its category named.
Standard library only.
"""

#: Longest message kept of a library's warning [characters].
MAX_CHARS = 500


def library_warning_text(message: Warning | str, category: type[Warning]) -> str:
    """Return a library's warning as the text of an fmu-ctrl warning line.

    Parameters
    ----------
    message : Warning or str
    category : type
        The warning's class (``RuntimeWarning``, scipy's ``IntegrationWarning``, ...).

    Returns
    -------
    str
        E.g. ``"overflow encountered in multiply (RuntimeWarning from the numerical
        libraries)"``, on one line.
    """
    text = " ".join(str(message).split())
    if len(text) > MAX_CHARS:
        text = text[: MAX_CHARS - 3] + "..."
    return f"{text} ({category.__name__} from the numerical libraries)"
