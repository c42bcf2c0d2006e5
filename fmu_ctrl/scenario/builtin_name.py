"""How a scenario names a built-in plant: ``plant.fmu`` is ``"builtin"`` or ``"builtin:<Model>"``.

The one parser of the prefix: the scenario's checks, its conversion, the
baselines' refusal of vendor FMUs and the sweep's FMU hashing all ask
:func:`builtin_model_named` instead of matching the string themselves.
Standard library only (the scenario's other modules import it).
"""

#: ``plant.fmu`` of the built-in plant, alone or before ``:<Model>``.
BUILTIN_PLANT = "builtin"
#: The model ``"builtin"`` alone names: the paper's arm.
BUILTIN_DEFAULT_MODEL = "TwoLinkArm"


def builtin_model_named(fmu: str) -> str | None:
    """Return the built-in model a ``plant.fmu`` value names, None for an FMU file.

    Parameters
    ----------
    fmu : str
        ``"builtin"`` (the default model), ``"builtin:<Model>"``, or an FMU path.

    Returns
    -------
    str or None
        The model (``""`` for ``"builtin:"`` with the name missing); None for a file.
    """
    if fmu == BUILTIN_PLANT:
        return BUILTIN_DEFAULT_MODEL
    prefix = f"{BUILTIN_PLANT}:"
    return fmu[len(prefix) :] if fmu.startswith(prefix) else None
