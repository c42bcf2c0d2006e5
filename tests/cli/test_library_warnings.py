"""numpy's and scipy's warnings reach stderr as fmu-ctrl's one-line messages, never raw.

Cause 9 of issue 24: ``simulation.rtol = 1e-300`` passes the checks, and scipy
warns that it raises it to 2.2e-14, printed as ``/.../continuous.py:328:
UserWarning: ...`` by the child or by fmu-ctrl itself.
"""

import pytest
from helpers import PAPER, run_cli


@pytest.mark.parametrize("place", ["--isolate", "--no-isolate"])
def test_a_scipy_warning_is_one_fmu_ctrl_line(tmp_path, place):
    proc = run_cli(
        "simulate", PAPER, "--quiet", place, "--set", f"output.directory={tmp_path / 'out'}",
        "--set", "output.figures=false", "--set", "simulation.stop_time=0.05",
        "--set", "simulation.rtol=1e-300",
    )  # fmt: skip
    assert proc.returncode in (0, 1), proc.stderr
    lines = proc.stderr.splitlines()
    assert all(line.startswith("fmu-ctrl: ") for line in lines), proc.stderr
    assert (
        "fmu-ctrl: warning: At least one element of `rtol` is too small. Setting `rtol = "
        "np.maximum(rtol, 2.220446049250313e-14)`. (UserWarning from the numerical libraries)"
    ) in lines
