"""``fmu-ctrl export-controller``: the scenario's controller as a co-simulation FMU."""

import argparse
from pathlib import Path

from fmu_ctrl.cli.arguments import Commands
from fmu_ctrl.files import refuse_unsafe_target
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.sim.status import EXIT_OK


def add_parser(commands: Commands) -> None:
    """Add ``export-controller``: the scenario's controller for other FMI tools."""
    export = commands.add_parser(
        "export-controller", help="write the scenario's controller as a co-simulation FMU"
    )
    export.add_argument("scenario", type=Path, help="scenario JSON file")
    export.add_argument("-o", "--output", type=Path, required=True, help="FMU file to write")
    export.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                        help="FMI version (co-simulation either way; default 2)")  # fmt: skip
    export.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl export-controller``."""
    from fmu_ctrl.export.controller_fmu import export_controller
    from fmu_ctrl.export.switching_fmu import fmu_kind
    from fmu_ctrl.scenario.scenario import load_scenario

    refuse_unsafe_target(args.output)  # before the compiler runs
    scenario = load_scenario(args.scenario)
    path = export_controller(scenario, args.output, fmu_kind(scenario), args.fmi_version)
    print(f"wrote {quote_text(str(path))}")
    return EXIT_OK
