"""fmu-ctrl: a Nussbaum-function PID controller driving FMI 2.0 plant FMUs."""

__version__ = "0.1.0"
