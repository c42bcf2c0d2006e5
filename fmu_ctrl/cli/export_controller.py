"""``fmu-ctrl export-controller``: the scenario's controller as a co-simulation FMU."""

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from fmu_ctrl.cli.arguments import Commands, add_export_arguments, run_export

if TYPE_CHECKING:
    from fmu_ctrl.scenario.scenario import Scenario


def add_parser(commands: Commands) -> None:
    """Add ``export-controller``: the scenario's controller for other FMI tools."""
    export = commands.add_parser(
        "export-controller", help="write the scenario's controller as a co-simulation FMU"
    )
    add_export_arguments(export, "FMU file to write")
    export.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                        help="FMI version (co-simulation either way; default 2)")  # fmt: skip
    export.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl export-controller``."""
    from fmu_ctrl.export.controller_fmu import export_controller
    from fmu_ctrl.export.switching_fmu import fmu_kind

    def exported(scenario: "Scenario", output: Path) -> Path:
        return export_controller(scenario, output, fmu_kind(scenario), args.fmi_version)

    return run_export(args, exported)
