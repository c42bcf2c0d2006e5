"""``fmu-ctrl validate``: check scenario files, and the FMU each names, without running them."""

import argparse
import sys
from pathlib import Path

from fmu_ctrl.cli.arguments import (
    Commands,
    add_compile_sources_flag,
    add_limit_flags,
    add_set_flag,
    add_verbose_flag,
    cli_overrides,
    load_checked_scenario,
    positive_float,
    source_name,
)
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.sim.status import EXIT_INPUT, EXIT_OK


def add_parser(commands: Commands) -> None:
    """Add ``validate``: check scenario files without running them."""
    validate = commands.add_parser("validate", help="check scenario files without running them")
    validate.add_argument("scenarios", type=Path, nargs="+", metavar="SCENARIO",
                          help="scenario JSON files (- reads stdin)")  # fmt: skip
    validate.add_argument("--stop-time", type=positive_float, help="as for simulate [s]")
    add_compile_sources_flag(validate)
    add_set_flag(validate)
    add_verbose_flag(validate, "the settings each scenario would run with, where files would go")
    add_limit_flags(validate)
    validate.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl validate``: one line per file, status 2 if any is bad.

    The FMU the scenario names goes through the run's preflight too (archive
    safety, binary for this platform, interface, mapping, causality,
    parameters), without extracting or loading it.
    """
    from fmu_ctrl.fmu.plant import open_plant
    from fmu_ctrl.sim.recording import check_recorded_columns

    cli_overrides(args)  # a malformed --set is one error, not one per file
    status = EXIT_OK
    for path in args.scenarios:
        try:
            scenario = load_checked_scenario(path, args)
            # The run's own preflight: archive, interface, mapping, causality, parameters.
            mode = scenario.simulation.mode
            plant = open_plant(scenario.plant, scenario.joints, mode, load=False)
            check_recorded_columns(scenario, plant.has_torques)
        except InputError as exc:
            print(f"fmu-ctrl: error: {quote_text(str(exc))}", file=sys.stderr)
            status = EXIT_INPUT
        else:
            print(f"{quote_text(source_name(path))}: ok")
            if args.verbose:
                from fmu_ctrl.cli.verbose import scenario_lines

                print("\n".join(scenario_lines(scenario, cli_overrides(args))))
    return status
