"""``fmu-ctrl export-ssp``: the closed loop (plant FMU, controller FMU) as an SSP 1.0 file."""

import argparse

from fmu_ctrl.cli.arguments import Commands, add_export_arguments, run_export


def add_parser(commands: Commands) -> None:
    """Add ``export-ssp``: the closed loop for other FMI tools."""
    ssp = commands.add_parser(
        "export-ssp", help="write the closed loop (plant FMU, controller FMU) as an SSP 1.0 file"
    )
    add_export_arguments(ssp, "SSP file to write")
    ssp.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl export-ssp``."""
    from fmu_ctrl.export.ssp import export_ssp

    return run_export(args, export_ssp)
