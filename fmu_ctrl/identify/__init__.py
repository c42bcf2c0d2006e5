"""``fmu-ctrl identify``: the inertia range and mapping checks of a black-box plant FMU."""
