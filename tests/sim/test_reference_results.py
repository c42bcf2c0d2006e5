"""The four reference runs, column by column, against the stored results (to 1e-12).

Regenerate the stored files with ``python tools/reference_runs.py`` only when a
change alters the numbers on purpose, in the same commit, saying why.
"""

import importlib.util

import numpy as np
import pytest
from helpers import ROOT

SCRIPT = ROOT / "tools" / "reference_runs.py"
spec = importlib.util.spec_from_file_location("reference_runs", SCRIPT)
reference_runs = importlib.util.module_from_spec(spec)
spec.loader.exec_module(reference_runs)


@pytest.mark.parametrize("name", reference_runs.RUNS)
def test_run_matches_the_stored_reference(name, tmp_path, plant_fmu_path, three_link_fmu_path):
    stored = reference_runs.read_stored(name)
    data = reference_runs.run_short(name, tmp_path)[:: reference_runs.EVERY]
    assert list(data.dtype.names) == list(stored)
    for column, expected in stored.items():
        np.testing.assert_allclose(data[column], expected, rtol=1e-12, atol=1e-12, err_msg=column)
