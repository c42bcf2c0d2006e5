"""Building the tests' vendor-style FMUs from their pythonfmu / pythonfmu3 sources."""

import os
import subprocess
import sys
from pathlib import Path

from helpers import DATA

VENDOR = DATA / "vendor"


def build_vendor_fmu(
    script: str, dest: Path, *project_files: str, builder: str = "pythonfmu"
) -> Path:
    """Build ``tests/data/vendor/<script>`` with `builder` (``pythonfmu`` or ``pythonfmu3``).

    Runs the builder as a user would (a subprocess, in the vendor folder, no
    bytecode written there); `project_files` are shipped beside the script.

    Returns
    -------
    Path
        ``dest/<script stem>.fmu``.
    """
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    command = [
        sys.executable,
        "-m",
        builder,
        "build",
        "-f",
        script,
        *project_files,
        "-d",
        str(dest),
    ]
    proc = subprocess.run(command, cwd=VENDOR, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, f"{builder} build failed:\n{proc.stdout}\n{proc.stderr}"
    fmu = dest / f"{Path(script).stem}.fmu"
    assert fmu.is_file(), f"{builder} build wrote {sorted(p.name for p in dest.iterdir())}"
    return fmu
