"""``fmu-ctrl sweep``: a sweep file's runs in parallel, locally or on a Dask cluster."""

import argparse
import os
import sys
from pathlib import Path

from fmu_ctrl.cli.arguments import (
    Commands,
    add_isolation_flags,
    add_set_flag,
    add_verbose_flag,
    cli_overrides,
    positive_int,
)
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.sim.status import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK


def add_parser(commands: Commands) -> None:
    """Add ``sweep``: a sweep file's runs, in parallel."""
    sweep = commands.add_parser(
        "sweep", help="run a sweep file's runs in parallel (docs/sweeps.md)"
    )
    sweep.add_argument("sweep", type=Path, help="sweep JSON file")
    sweep.add_argument("-o", "--out", type=Path,
                       help="output folder (default: results/sweeps/<name>)")  # fmt: skip
    add_set_flag(sweep, " in the base scenario (after the sweep's set)")
    sweep.add_argument("--workers", type=positive_int, help="local processes (default: CPU count)")
    sweep.add_argument(
        "--dask", metavar="ADDRESS", help="run on a Dask scheduler, e.g. tcp://host:8786"
    )
    sweep.add_argument("--resume", action="store_true", help="keep finished runs and skip them")
    talk = sweep.add_mutually_exclusive_group()
    talk.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    add_verbose_flag(talk, "the sweep's size and every file written")
    add_isolation_flags(sweep)
    sweep.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl sweep``: exit 0 when every run finished, 130 after Ctrl-C."""
    from fmu_ctrl.isolation.child import DEFAULT_STALL_TIMEOUT
    from fmu_ctrl.process.interrupts import RunSignals, masked
    from fmu_ctrl.sweep.dask_cluster import DaskExecutor
    from fmu_ctrl.sweep.executor import LocalExecutor
    from fmu_ctrl.sweep.file import load_sweep
    from fmu_ctrl.sweep.run import run_sweep as run_all
    from fmu_ctrl.sweep.run import sweep_directory, write_sweep_outputs

    sweep = load_sweep(args.sweep, cli_overrides(args), "--set")
    out = args.out if args.out is not None else Path("results/sweeps") / sweep.name
    if args.dask is not None and args.workers is not None:
        raise InputError("--workers is for local processes: a Dask cluster has its own")
    timeout = args.timeout if args.timeout is not None else DEFAULT_STALL_TIMEOUT
    # The folder is checked and locked for the whole sweep, before any worker starts.
    with sweep_directory(out, args.resume) as directory:
        if args.dask is not None:
            executor = DaskExecutor(args.dask)
            facts = {"kind": "dask", "address": args.dask, "workers": executor.workers}
        else:
            executor = LocalExecutor(args.workers or os.cpu_count() or 1)
            facts = {"kind": "local", "workers": executor.workers}
        # SIGTERM as Ctrl-C; the first signal interrupts the runs, never the writing.
        with RunSignals(leaving_after_interrupt=True) as signals:
            try:
                with signals.interruptible():
                    records, progress = run_all(
                        sweep, directory.path, executor, resume=args.resume,
                        isolate=args.isolate, timeout=timeout, quiet=args.quiet,
                    )  # fmt: skip
            finally:
                if args.dask is not None:
                    executor.close()
            with masked():  # never half the files: sweep.json is written last
                written = write_sweep_outputs(records, sweep, progress, directory, facts)
    if not args.quiet:
        from fmu_ctrl.sweep.output import tracks

        tracked = sum(tracks(r) for r in records.values())
        print(f"runs        {len(records)}/{progress.total} finished ({progress.resumed} resumed), "
              f"{progress.failed} failed or diverged this time")  # fmt: skip
        print(f"tracking    {tracked}/{len(records)} runs (max |e_i| over the last quarter <= "
              f"{sweep.tracking_tolerance:g} rad)")  # fmt: skip
        print(f"results     {quote_text(str(out))}/ ({len(written)} files)")
    if args.verbose:
        from fmu_ctrl.cli.verbose import sweep_lines

        print("\n".join(sweep_lines(sweep, facts, cli_overrides(args), written)))
    kept = f"{len(records)} finished runs kept in {quote_text(str(out))}"
    if progress.interrupted:
        print(f"fmu-ctrl: interrupted: {kept}", file=sys.stderr)
        return EXIT_INTERRUPTED
    stopped = getattr(executor, "stopped", None)  # a Dask cluster that lost its workers
    if stopped is not None:
        print(f"fmu-ctrl: error: {quote_text(stopped)}; {kept} (--resume continues)",
              file=sys.stderr)  # fmt: skip
        return EXIT_FAILED
    return EXIT_OK
