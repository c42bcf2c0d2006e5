"""``fmu-ctrl identify``: the inertia range and mapping checks of a plant, from the FMU alone.

Exit status: 0 when no check flags the mapping, 1 when one does (the design
block is printed and written either way), 2 for bad input.
"""

import argparse
import json
from pathlib import Path

from fmu_ctrl.cli.arguments import Commands
from fmu_ctrl.sim.status import EXIT_FAILED, EXIT_OK


def add_parser(commands: Commands) -> None:
    """Add ``identify`` to the sub-commands."""
    identify = commands.add_parser(
        "identify",
        help="estimate the inertia range from open-loop experiments and check the mapping",
    )
    identify.add_argument("scenario", type=Path, help="scenario file (its plant and mapping)")
    identify.add_argument(
        "--grid", type=int, default=4, metavar="N",
        help="angles per joint of the pose grid (N**n poses; default 4, pi/2 apart)",
    )  # fmt: skip
    identify.add_argument(
        "-o", "--out", type=Path, default=None, metavar="FILE",
        help="also write the design block as JSON to FILE",
    )  # fmt: skip
    identify.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl identify``."""
    from fmu_ctrl.exceptions import InputError
    from fmu_ctrl.files import refuse_unsafe_target, replace_file
    from fmu_ctrl.fmu.mapping_hints import gear_parameters
    from fmu_ctrl.fmu.preflight import read_interface
    from fmu_ctrl.identify.checks import mapping_checks
    from fmu_ctrl.identify.report import design_block, report_lines
    from fmu_ctrl.identify.run import identify
    from fmu_ctrl.outputs.echo import quote_text
    from fmu_ctrl.scenario.scenario import load_scenario

    if args.grid < 2:
        raise InputError(f"--grid must be at least 2, got {args.grid}")
    if args.out is not None:
        refuse_unsafe_target(args.out)
    scenario = load_scenario(args.scenario)
    found = identify(scenario, args.grid)
    interface = read_interface(found.bench.fmu.path)
    starts = {v.name: v.start for v in interface.with_causality("parameter")}
    starts.update({k: repr(v) for k, v in scenario.plant.parameters.items() if k in starts})
    checks = mapping_checks(scenario, found, gear_parameters(starts.items()))
    lines = report_lines(str(args.scenario), found, checks)
    print("\n".join(quote_text(line) for line in lines))
    if args.out is not None:
        replace_file(args.out, (json.dumps(design_block(found), indent=2) + "\n").encode())
        print(f"wrote {quote_text(str(args.out))}")
    return EXIT_FAILED if any(c.verdict == "flag" for c in checks) else EXIT_OK
