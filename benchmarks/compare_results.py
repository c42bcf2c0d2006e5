"""Run the four reference scenarios at full length, or compare two runs of them byte for byte.

``python benchmarks/compare_results.py run OUT_DIR`` runs ``scenarios/paper.json``,
``paper_kappa_neg.json``, ``three_link.json`` and ``paper.json`` switched to sampled
co-simulation at 0.2 ms, each into ``OUT_DIR/<name>`` (through the CLI, as a user
would).  ``python benchmarks/compare_results.py compare BEFORE_DIR AFTER_DIR``
prints, for each run, whether the two ``results.csv`` are byte-identical and their
SHA-256.  It prints figures only; it asserts nothing (the lasting check is
``tests/sim/test_reference_results.py``).
"""

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from reference_runs import RUNS, scenario_document  # noqa: E402  (a script beside the package)


def run_all(out: Path) -> None:
    """Run the four scenarios through ``fmu-ctrl simulate`` into ``out/<name>``."""
    cli = Path(sys.executable).with_name("fmu-ctrl")
    with tempfile.TemporaryDirectory() as tmp:
        for name in RUNS:
            path = Path(tmp) / f"{name}.json"
            path.write_text(json.dumps(scenario_document(name)))
            done = subprocess.run(
                [str(cli), "simulate", str(path), "--out", str(out / name)],
                capture_output=True,
                text=True,
                check=False,
            )
            print(f"{name:18s} exit {done.returncode}")


def digest(path: Path) -> str:
    """Return the SHA-256 of a file, or ``missing``."""
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else "missing"


def compare(before: Path, after: Path) -> None:
    """Print, for each run, whether the two results.csv files are byte-identical."""
    for name in RUNS:
        old, new = before / name / "results.csv", after / name / "results.csv"
        same = old.exists() and new.exists() and old.read_bytes() == new.read_bytes()
        size = new.stat().st_size if new.exists() else 0
        verdict = "identical" if same else "DIFFERENT"
        print(f"{name:18s} {verdict:9s} {size:9d} bytes  sha256 {digest(new)[:16]}")


def main() -> None:
    """Parse the command line and run or compare."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("run").add_argument("out", type=Path)
    cmp = sub.add_parser("compare")
    cmp.add_argument("before", type=Path)
    cmp.add_argument("after", type=Path)
    args = parser.parse_args()
    if args.command == "run":
        run_all(args.out)
    else:
        compare(args.before, args.after)


if __name__ == "__main__":
    main()
