"""``fmu-ctrl tune``: gain tuning with Optuna over a set of scenarios (docs/tuning.md)."""
