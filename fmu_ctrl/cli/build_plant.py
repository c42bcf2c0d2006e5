"""``fmu-ctrl build-plant``: a built-in plant FMU written to a file."""

import argparse
from pathlib import Path

from fmu_ctrl.cli.arguments import Commands
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.files import refuse_unsafe_target
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.sim.status import EXIT_OK


def add_parser(commands: Commands) -> None:
    """Add ``build-plant``: a built-in plant FMU written to a file."""
    from fmu_ctrl.builtin.arm_catalogue import BUILTIN_MODELS, MODEL_IDENTIFIER

    build = commands.add_parser("build-plant", help="build a built-in plant FMU")
    build.add_argument("-o", "--output", type=Path, required=True, help="FMU file to write")
    build.add_argument(
        "--model", default=MODEL_IDENTIFIER, choices=BUILTIN_MODELS,
        help=f"which built-in arm: {'|'.join(BUILTIN_MODELS)} (default {MODEL_IDENTIFIER})",
    )  # fmt: skip
    build.add_argument(
        "--fmi-version", type=int, default=2, choices=(2, 3),
        help="FMI 2.0 or 3.0 (default 2); both offer Model Exchange and Co-Simulation",
    )  # fmt: skip
    build.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl build-plant``."""
    from fmu_ctrl.builtin.build import build_plant
    from fmu_ctrl.outputs.directory import os_reason

    target = args.output
    refuse_unsafe_target(target)  # before the compiler runs; the writer checks again
    try:
        path = build_plant(target, args.model, args.fmi_version)
    except OSError as exc:
        raise InputError(f"{target}: cannot write: {os_reason(exc)}") from None
    print(f"wrote {quote_text(str(path))}")
    return EXIT_OK
