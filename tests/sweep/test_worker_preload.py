"""The sweep forkserver's preload list names modules that exist, and only what a run needs."""

import importlib.util
import subprocess
import sys

from helpers import ROOT

from fmu_ctrl.sweep.executor import WORKER_PRELOAD


def test_every_preloaded_module_resolves():
    """A module path written as a string is checked by no import: a renamed one fails here."""
    missing = [name for name in WORKER_PRELOAD if importlib.util.find_spec(name) is None]
    assert not missing, missing


def test_a_worker_needs_no_python_control():
    """Nothing a run imports loads python-control (only the design review does)."""
    assert not [name for name in WORKER_PRELOAD if name.split(".")[0] == "control"]
    code = (
        "import sys, importlib\n"
        f"for name in {WORKER_PRELOAD!r}: importlib.import_module(name)\n"
        "assert 'control' not in sys.modules and 'scipy.signal' not in sys.modules\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
