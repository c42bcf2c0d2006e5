"""``fmu-ctrl export-container``: the scenario's closed loop as one FMU for any FMI importer."""

import argparse
from pathlib import Path

from fmu_ctrl.cli.arguments import Commands
from fmu_ctrl.files import refuse_unsafe_target
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.sim.status import EXIT_OK


def add_parser(commands: Commands) -> None:
    """Add ``export-container``: the closed loop for any FMI importer."""
    container = commands.add_parser(
        "export-container",
        help="write the closed loop (plant FMU, controller FMU) as one FMI 2.0 container FMU",
    )
    container.add_argument("scenario", type=Path, help="scenario JSON file")
    container.add_argument("-o", "--output", type=Path, required=True,
                           help="FMU file to write (e.g. Loop.fmu)")  # fmt: skip
    container.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl export-container``."""
    from fmu_ctrl.export.container import export_container
    from fmu_ctrl.scenario.scenario import load_scenario

    refuse_unsafe_target(args.output)  # before the compiler runs
    path = export_container(load_scenario(args.scenario), args.output)
    print(f"wrote {quote_text(str(path))}")
    return EXIT_OK
