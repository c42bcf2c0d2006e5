"""The paper's figures, plus the Nussbaum gain, drawn with matplotlib's Agg backend."""

import matplotlib

matplotlib.use("Agg")  # files only: no display, same pixels on every machine

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from fmu_ctrl.metrics import joint_columns  # noqa: E402

FIGURE_SIZE = (7.0, 4.0)


def joint_figure(
    data: np.ndarray, signals: list[tuple[str, str]], ylabel: str, title: str
) -> Figure:
    """Return a figure with one line per joint and per signal.

    Parameters
    ----------
    data : numpy structured array
        Results.
    signals : list of (column prefix, label)
        Per-joint signals to draw; a prefix ending in ``_d`` is drawn dashed.
    ylabel, title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=FIGURE_SIZE, layout="constrained")
    t = data["time"]
    for prefix, label in signals:
        columns = joint_columns(data, prefix)
        for j in range(columns.shape[1]):
            style = "--" if prefix.endswith("_d") else "-"
            ax.plot(t, columns[:, j], style, color=f"C{j}", label=f"{label}$_{j + 1}$")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", ncols=2)
    return fig


def scalar_figure(data: np.ndarray, column: str, ylabel: str, title: str) -> Figure:
    """Return a figure of one scalar column against time."""
    fig, ax = plt.subplots(figsize=FIGURE_SIZE, layout="constrained")
    ax.plot(data["time"], data[column], color="C0")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    return fig


def nussbaum_figure(data: np.ndarray, sign_change_times: list[float]) -> Figure:
    """Return zeta and N(zeta) against time with N's sign changes marked."""
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=FIGURE_SIZE, layout="constrained")
    top.plot(data["time"], data["zeta"], color="C0")
    top.set_ylabel(r"$\zeta$")
    top.set_title(r"Nussbaum gain: $\zeta(t)$ and $N(\zeta)$ (red: sign changes of $N$)")
    bottom.plot(data["time"], data["N"], color="C1")
    bottom.axhline(0.0, color="k", linewidth=0.5)
    bottom.set_ylabel(r"$N(\zeta)$")
    bottom.set_xlabel("time [s]")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
        for t in sign_change_times:
            ax.axvline(t, color="red", linewidth=0.8, alpha=0.7)
    return fig


def paper_figures(data: np.ndarray, sign_change_times: list[float]) -> dict[str, Figure]:
    """Return the paper's five figures and the Nussbaum figure, keyed by file name.

    Parameters
    ----------
    data : numpy structured array
        Results of a run.
    sign_change_times : list of float
        Times at which N(zeta) changed sign.

    Returns
    -------
    dict of str to Figure
        Close each with :func:`matplotlib.pyplot.close` once saved.
    """
    return {
        "positions.png": joint_figure(
            data, [("q_d", "$q_d$"), ("q", "$q$")], "angle [rad]",
            "Desired and actual joint positions",
        ),
        "velocities.png": joint_figure(
            data, [("qd_d", r"$\dot q_d$"), ("qd", r"$\dot q$")], "angular velocity [rad/s]",
            "Desired and actual joint velocities",
        ),
        "psi.png": joint_figure(
            data, [("Psi", r"$\Psi$")], r"$\Psi$", r"Filtered PID error $\Psi(t)$"
        ),
        "nn_weights.png": scalar_figure(
            data, "psi_hat_norm", r"$\|\hat\psi\|$", "Norm of the NN weights"
        ),
        "control.png": joint_figure(data, [("u", "$u$")], "u [N m]", "Control input"),
        "nussbaum.png": nussbaum_figure(data, sign_change_times),
    }  # fmt: skip
