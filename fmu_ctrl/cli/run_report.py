"""What ``simulate`` prints while and after it runs: the progress bar, the end-of-run figures."""

from pathlib import Path
from typing import TYPE_CHECKING

from fmu_ctrl.outputs.echo import quote_text

if TYPE_CHECKING:
    from fmu_ctrl.sim.recording import SimulationResult


def print_run_summary(
    result: "SimulationResult", directory: Path, written: list[Path], tolerance: float
) -> None:
    """Print the end-of-run figures a user looks at first."""
    from fmu_ctrl.outputs.metrics import nussbaum_diagnostics, tracking_metrics

    data = result.data
    print(f"status      {result.status} at t = {result.end_time:g} s")
    if len(data) > 1:
        m = tracking_metrics(data)
        z = nussbaum_diagnostics(data)

        def fmt(values: list[float]) -> str:
            return "  ".join(f"{v:.4g}" for v in values)

        print(f"final |e|   {fmt(m['final_abs_e'])} rad")
        print(f"max |e|     {fmt(m['max_abs_e_last_quarter'])} rad over the last quarter")
        print(f"max |u|     {fmt(m['max_abs_u'])}")
        changes = z["N_sign_changes"]
        print(f"zeta        {z['final_zeta']:.4g} final, N(zeta) changed sign {changes} times")
        print(f"tracking    {tracking_line(result, tolerance)}")
    print(f"work        {work_line(result.solver_stats)}, {result.wall_time:.2f} s wall")
    print(f"results     {quote_text(str(directory))}/ ({len(written)} files)")


def tracking_line(result: "SimulationResult", tolerance: float) -> str:
    """Return the tracking verdict, the time to track and the late sign changes as one phrase."""
    from fmu_ctrl.outputs.metrics import tracking_verdict

    verdict = tracking_verdict(result.data, result.status, tolerance)
    times = ", ".join("never" if t is None else f"{t:.4g} s" for t in verdict["time_to_track"])
    late = f"{verdict['late_sign_changes']} sign changes after {verdict['settle_time']:g} s"
    return f"{verdict['verdict']} (tolerance {tolerance:g} rad); time to track {times}; {late}"


def work_line(stats: dict[str, int]) -> str:
    """Return the solver or control-loop counters as one phrase."""
    labels = {
        "nfev": "rhs evaluations",
        "steps": "solver steps",
        "control_steps": "control steps",
        "plant_rhs_evaluations": "plant rhs evaluations",
        "do_step_calls": "doStep calls",
    }
    return ", ".join(f"{stats[key]} {label}" for key, label in labels.items() if key in stats)
