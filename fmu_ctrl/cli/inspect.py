"""``fmu-ctrl inspect``: an FMU's interface and a plant block for it."""

import argparse
from pathlib import Path

from fmu_ctrl.cli.arguments import Commands
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.sim.status import EXIT_OK


def add_parser(commands: Commands) -> None:
    """Add ``inspect``: an FMU's interface and a plant block for it."""
    inspect = commands.add_parser("inspect", help="show an FMU's interface and a plant block")
    inspect.add_argument("fmu", type=Path, help="FMU file")
    inspect.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl inspect``."""
    from fmu_ctrl.fmu.interface import interface_report
    from fmu_ctrl.fmu.preflight import read_interface

    if not args.fmu.is_file():
        raise InputError(f"{args.fmu}: no such FMU file")
    print(interface_report(read_interface(args.fmu)))
    return EXIT_OK
