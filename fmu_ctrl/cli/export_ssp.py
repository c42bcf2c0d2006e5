"""``fmu-ctrl export-ssp``: the closed loop (plant FMU, controller FMU) as an SSP 1.0 file."""

import argparse
from pathlib import Path

from fmu_ctrl.cli.arguments import Commands
from fmu_ctrl.files import refuse_unsafe_target
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.sim.status import EXIT_OK


def add_parser(commands: Commands) -> None:
    """Add ``export-ssp``: the closed loop for other FMI tools."""
    ssp = commands.add_parser(
        "export-ssp", help="write the closed loop (plant FMU, controller FMU) as an SSP 1.0 file"
    )
    ssp.add_argument("scenario", type=Path, help="scenario JSON file")
    ssp.add_argument("-o", "--output", type=Path, required=True, help="SSP file to write")
    ssp.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl export-ssp``."""
    from fmu_ctrl.export.ssp import export_ssp
    from fmu_ctrl.scenario.scenario import load_scenario

    refuse_unsafe_target(args.output)  # before the compiler runs
    path = export_ssp(load_scenario(args.scenario), args.output)
    print(f"wrote {quote_text(str(path))}")
    return EXIT_OK
