"""Nussbaum PID gains no double-precision run integrates are refused before anything runs.

Issue 24: ``--set controller.alpha=1e200`` (likewise ``adaptation_gain`` and
``k_delta``) passed the checks and kept a 1 s continuous run in the stiff
solver past 120 s, until ``max_wall_time``.  Above 1/eps a gain times an O(1)
signal leaves the O(1) terms of its sum below rounding
(fmu_ctrl/sim/limits.py, ``MAX_GAIN``).  The corpus files
66-68 in tests/data/bad_scenarios/ are the same in a scenario file.
"""

import pytest

from fmu_ctrl.cli.main import main

FIELDS = ["alpha", "adaptation_gain", "k_delta"]


@pytest.mark.parametrize("field", FIELDS)
@pytest.mark.parametrize("value", ["1e200", "1e16", "inf"])
def test_a_huge_gain_set_on_the_command_line_is_one_line_naming_it(field, value, capsys):
    assert main(["validate", "scenarios/paper.json", "--set", f"controller.{field}={value}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"fmu-ctrl: error: scenarios/paper.json: controller.{field}: "), err


@pytest.mark.parametrize("field", FIELDS)
def test_a_large_gain_below_the_bound_passes(field, capsys):
    assert main(["validate", "scenarios/paper.json", "--set", f"controller.{field}=1e15"]) == 0
