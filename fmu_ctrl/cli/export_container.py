"""``fmu-ctrl export-container``: the scenario's closed loop as one FMU for any FMI importer."""

import argparse

from fmu_ctrl.cli.arguments import Commands, add_export_arguments, run_export


def add_parser(commands: Commands) -> None:
    """Add ``export-container``: the closed loop for any FMI importer."""
    container = commands.add_parser(
        "export-container",
        help="write the closed loop (plant FMU, controller FMU) as one FMI 2.0 container FMU",
    )
    add_export_arguments(container, "FMU file to write (e.g. Loop.fmu)")
    container.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl export-container``."""
    from fmu_ctrl.export.container import export_container

    return run_export(args, export_container)
