"""Plant FMUs, and the only place fmpy is imported.

Archive checks, preflight, interface and units, the plant wrapper, raw FMI
calls, the refusal of non-finite values (non_finite.py), the identity a run keeps.
"""
