"""A run's figures: the paper's five, the tracking error and the Nussbaum gain.

Drawn on bare :class:`matplotlib.figure.Figure` objects (no pyplot state) with
one fixed layout: margins set once rather than computed by constrained layout,
which would lay every figure out twice and cost more than the drawing itself
(docs/performance.md).  The files of a run are drawn one after the other on one
:class:`Sheet` (one Figure on one Agg canvas), so matplotlib's caches of text
metrics and parsed mathtext, which belong to the canvas's renderer, serve every
figure: the time axis, titles and legend entries are laid out once.  Every figure
names the scenario, marks where a run diverged or was stopped, and labels the
command with the unit the plant mapping gives it.
"""

import io
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FixedLocator, FormatStrFormatter, NullLocator

from fmu_ctrl.outputs.figure_data import (
    FIGURE_STEMS,
    FORMATS,
    PNG_COMPRESS_LEVEL,
    STABLE_METADATA,
    figure_file_names,
    rehearsal_data,
    spike_threshold,
    symlog_ticks,
)
from fmu_ctrl.outputs.metrics import joint_columns

__all__ = ["FIGURE_STEMS", "FORMATS", "figure_file_names"]  # re-exported: the figure files' names

FIGURE_SIZE = (7.0, 4.0)  # inches
#: Fixed margins as fractions of the figure: room for the labels of a 7 x 4 in figure.
MARGINS = {"left": 0.125, "right": 0.97, "bottom": 0.12, "top": 0.84, "hspace": 0.12}
#: Tops of the two lines under the title: the scenario; notes (left) and the stop marker (right).
SUBTITLE_Y, NOTE_Y = 0.915, 0.882
#: The figures :func:`rehearse` draws: one per layout, between them log and symlog
#: axes, a legend, the stop marker's text and most of the mathtext.  Not all seven:
#: the rest warms little more, and a rehearsal still drawing when the run ends
#: delays the run's figures by up to one figure (measured: docs/performance.md).
REHEARSED = ("psi", "tracking_error")


@dataclass(frozen=True)
class RunLabels:
    """What the figures say about the run besides the data.

    Attributes
    ----------
    scenario : str
        Scenario name, shown on every figure.
    status : str
        ``"ok"``, ``"diverged"``, ``"failed"`` or ``"interrupted"``.
    end_time : float
        Simulated time reached; marked when the status is not ``"ok"``.
    command_unit : str
        Unit of u as the plant mapping gives it (``"N m"`` for the built-in arms).
    """

    scenario: str
    status: str = "ok"
    end_time: float = 0.0
    command_unit: str = "N m"


def new_figure(
    labels: RunLabels, title: str, rows: int = 1, sheet: "Sheet | None" = None
) -> tuple[Figure, list[Axes]]:
    """Return a figure with `rows` axes sharing the time axis, titled and laid out.

    On `sheet`'s layout of that many panels when given, on a new Figure otherwise.
    """
    fig, axes = sheet.layout(rows) if sheet is not None else blank_layout(rows)
    fig.suptitle(title, x=MARGINS["left"], y=0.975, ha="left", va="top", fontsize=11)
    fig.text(MARGINS["left"], SUBTITLE_Y, f"scenario {labels.scenario}", fontsize=8,
             color="0.35", va="top")  # fmt: skip
    return fig, axes


def blank_layout(rows: int) -> tuple[Figure, list[Axes]]:
    """Return a new figure on an Agg canvas with `rows` empty panels sharing the time axis."""
    fig = Figure(figsize=FIGURE_SIZE)
    FigureCanvasAgg(fig)
    axes = list(np.atleast_1d(fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]))
    fig.subplots_adjust(**MARGINS)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    return fig, axes


def wipe(fig: Figure, axes: list[Axes]) -> None:
    """Return a used layout to what :func:`blank_layout` made, keeping its axes and their ticks.

    Removes every text of the figure and every line, patch, collection, text
    and legend of the panels; resets the y scale (with it the locators and
    formatters), the y label and the data limits.
    """
    for text in list(fig.texts):  # the title too: it is one of them
        text.remove()
    for ax in axes:
        for artist in [*ax.lines, *ax.patches, *ax.collections, *ax.texts]:
            artist.remove()
        if ax.legend_ is not None:
            ax.legend_.remove()
        ax.set_yscale("linear")
        ax.set_ylabel("")
        ax.relim()  # no artists left: the next ones set the limits afresh


def mark_stop(axes: list[Axes], labels: RunLabels) -> None:
    """Mark the time a run that did not finish ended at, on every axes."""
    if labels.status == "ok":
        return
    word = "diverged" if labels.status == "diverged" else f"{labels.status}, stopped"
    for ax in axes:
        ax.axvline(labels.end_time, color="red", linestyle="--", linewidth=1.0)
    fig = axes[0].figure
    text = f"{word}: last sample at t = {labels.end_time:.4g} s"
    fig.text(MARGINS["right"], NOTE_Y, text, fontsize=8, color="red", ha="right", va="top")


def draw_joints(ax: Axes, data: np.ndarray, prefix: str, label: str, **style: object) -> None:
    """Draw one line per joint of a per-joint signal; a ``_d`` (desired) one dashed."""
    columns = joint_columns(data, prefix)
    style = {"linestyle": "--" if prefix.endswith("_d") else "-", **style}
    for j in range(columns.shape[1]):
        ax.plot(data["time"], columns[:, j], color=f"C{j}", label=f"{label}$_{j + 1}$", **style)


def joint_figure(
    data: np.ndarray,
    labels: RunLabels,
    signals: list[tuple[str, str]],
    ylabel: str,
    title: str,
    sheet: "Sheet | None" = None,
) -> Figure:
    """Return a figure with one line per joint and per signal.

    Parameters
    ----------
    data : numpy structured array
        Results.
    labels : RunLabels
    signals : list of (column prefix, label)
        Per-joint signals to draw; a prefix ending in ``_d`` is drawn dashed.
    ylabel, title : str
    sheet : Sheet, optional
        Drawn on its layout (see :class:`Sheet`); a new Figure by default.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax,) = new_figure(labels, title, sheet=sheet)
    for prefix, label in signals:
        draw_joints(ax, data, prefix, label)
    ax.set_ylabel(ylabel)
    ax.legend(loc="best", ncols=2, fontsize=8)
    mark_stop([ax], labels)
    return fig


def spiky_joint_figure(
    data: np.ndarray,
    labels: RunLabels,
    prefix: str,
    label: str,
    ylabel: str,
    title: str,
    sheet: "Sheet | None" = None,
) -> Figure:
    """Return a per-joint signal on a symmetric-log axis when an initial spike would flatten it."""
    fig, (ax,) = new_figure(labels, title, sheet=sheet)
    draw_joints(ax, data, prefix, label)
    spiky_axis(ax, joint_columns(data, prefix), ylabel)
    mark_stop([ax], labels)
    return fig


def spiky_axis(ax: Axes, values: np.ndarray, ylabel: str) -> None:
    """Label a panel of `values`, on a symmetric-log axis when a spike would flatten them.

    Linear within their 90th percentile of |value| (shaded), logarithmic beyond;
    a note under the title says so.
    """
    threshold = spike_threshold(values)
    if threshold is not None:
        ax.set_yscale("symlog", linthresh=threshold)
        ax.yaxis.set_major_locator(FixedLocator(symlog_ticks(threshold, values)))
        ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.yaxis.set_minor_locator(NullLocator())
        ax.axhspan(-threshold, threshold, color="0.92", zorder=0)
        ax.figure.text(MARGINS["left"], NOTE_Y, f"linear within ±{threshold:.3g} (shaded), "
                       "logarithmic beyond", fontsize=8, color="0.35", va="top")  # fmt: skip
    ax.set_ylabel(ylabel)
    ax.legend(loc="best", ncols=2, fontsize=8)


def control_figure(data: np.ndarray, labels: RunLabels, sheet: "Sheet | None" = None) -> Figure:
    """Return u; with the deployment layer, also the command before its limits and its flags."""
    ylabel = f"u [{labels.command_unit}]"
    if "u_cmd[1]" not in (data.dtype.names or ()):
        return spiky_joint_figure(data, labels, "u", "$u$", ylabel, "Control input", sheet)
    title = "Control input: applied (solid) and before the limits (dotted)"
    fig, (top, bottom) = new_figure(labels, title, rows=2, sheet=sheet)
    draw_joints(top, data, "u", "$u$")
    draw_joints(top, data, "u_cmd", r"$u_{\mathrm{cmd}}$", linestyle=":", linewidth=1.2)
    spiky_axis(top, np.hstack([joint_columns(data, "u"), joint_columns(data, "u_cmd")]), ylabel)
    limits = joint_columns(data, "u_at_limit")
    flags = [(data["guard_active"], "K guard", "0.3")] + [
        (limits[:, j], f"limit $u_{j + 1}$", f"C{j}") for j in range(limits.shape[1])
    ]  # each a 0/1 step in its own row, named by its tick label
    for k, (values, _, color) in enumerate(flags):
        bottom.step(data["time"], k + 0.8 * (values != 0.0), where="post", color=color)
    bottom.set_yticks([k + 0.4 for k in range(len(flags))], [name for _, name, _ in flags])
    mark_stop([top, bottom], labels)
    return fig


def error_figure(data: np.ndarray, labels: RunLabels, sheet: "Sheet | None" = None) -> Figure:
    """Return the tracking error e(t) = q_d - q, linear above and |e| on a log axis below."""
    fig, (top, bottom) = new_figure(labels, "Tracking error $e = q_d - q$", rows=2, sheet=sheet)
    draw_joints(top, data, "e", "$e$")
    top.axhline(0.0, color="k", linewidth=0.5)
    top.set_ylabel("e [rad]")
    top.legend(loc="best", ncols=2, fontsize=8)
    e = joint_columns(data, "e")
    for j in range(e.shape[1]):
        # Exact zeros (e(0) when q(0) = q_d(0)) have no logarithm: leave them out.
        magnitude = np.where(e[:, j] != 0.0, np.abs(e[:, j]), np.nan)
        bottom.plot(data["time"], magnitude, color=f"C{j}")
    bottom.set_yscale("log")
    bottom.set_ylabel("|e| [rad]")
    mark_stop([top, bottom], labels)
    return fig


def scalar_figure(
    data: np.ndarray,
    labels: RunLabels,
    column: str,
    ylabel: str,
    title: str,
    sheet: "Sheet | None" = None,
) -> Figure:
    """Return a figure of one scalar column against time."""
    fig, (ax,) = new_figure(labels, title, sheet=sheet)
    ax.plot(data["time"], data[column], color="C0")
    ax.set_ylabel(ylabel)
    mark_stop([ax], labels)
    return fig


def nussbaum_figure(
    data: np.ndarray,
    labels: RunLabels,
    sign_change_times: list[float],
    sheet: "Sheet | None" = None,
) -> Figure:
    """Return zeta and N(zeta) against time with N's sign changes marked."""
    title = r"Nussbaum gain $\zeta(t)$ and $N(\zeta)$ (grey: sign changes of $N$)"
    fig, (top, bottom) = new_figure(labels, title, rows=2, sheet=sheet)
    top.plot(data["time"], data["zeta"], color="C0")
    top.set_ylabel(r"$\zeta$")
    bottom.plot(data["time"], data["N"], color="C1")
    bottom.axhline(0.0, color="k", linewidth=0.5)
    bottom.set_ylabel(r"$N(\zeta)$")
    for ax in (top, bottom):
        for t in sign_change_times:
            ax.axvline(t, color="0.5", linewidth=0.8, alpha=0.7)
    mark_stop([top, bottom], labels)
    return fig


def run_figures(
    data: np.ndarray, labels: RunLabels, sign_change_times: list[float]
) -> dict[str, Callable[..., Figure]]:
    """Return the figures of a run, by file stem, each as a function that draws it.

    Drawing on demand lets the caller render and drop one figure at a time.

    Parameters
    ----------
    data : numpy structured array
        Results of a run.
    labels : RunLabels
    sign_change_times : list of float
        Times at which N(zeta) changed sign.

    Returns
    -------
    dict of str to callable returning Figure
        Each callable takes an optional ``sheet`` to draw on (:class:`Sheet`).
    """
    return {
        "positions": partial(
            joint_figure, data, labels, [("q_d", "$q_d$"), ("q", "$q$")], "angle [rad]",
            "Desired and actual joint positions",
        ),
        "velocities": partial(
            joint_figure, data, labels, [("qd_d", r"$\dot q_d$"), ("qd", r"$\dot q$")],
            "angular velocity [rad/s]", "Desired and actual joint velocities",
        ),
        "tracking_error": partial(error_figure, data, labels),
        "psi": partial(
            spiky_joint_figure, data, labels, "Psi", r"$\Psi$", r"$\Psi$ [rad/s]",
            r"Filtered PID error $\Psi = \dot e + 2\gamma e + \gamma^2 \int e$",
        ),
        "nn_weights": partial(
            scalar_figure, data, labels, "psi_hat_norm", r"$\|\hat\psi\|$",
            "Norm of the NN weights",
        ),
        "control": partial(control_figure, data, labels),
        "nussbaum": partial(nussbaum_figure, data, labels, sign_change_times),
    }  # fmt: skip


def rendered(fig: Figure, fmt: str, dpi: float) -> bytes:
    """Return a figure rendered to `fmt` (png, svg, pdf) without date or version stamps."""
    buffer = io.BytesIO()
    extra = {"pil_kwargs": {"compress_level": PNG_COMPRESS_LEVEL}} if fmt == "png" else {}
    # A fixed salt makes the SVG element ids, and so the file, the same on every run.
    with matplotlib.rc_context({"svg.hashsalt": "fmu-ctrl", "svg.fonttype": "path"}):
        fig.savefig(buffer, format=fmt, dpi=dpi, metadata=STABLE_METADATA[fmt], **extra)
    return buffer.getvalue()


class Sheet:
    """Where the figures of a run are drawn in turn: one prepared layout per panel count.

    Each layout (a Figure on an Agg canvas, its panels and their ticks) is
    made once and wiped between figures (:func:`wipe`) instead of built
    again: making axes and ticks is a third of a figure's cost.  The canvas
    keeps its Agg renderer, and with it matplotlib's caches of text metrics
    and parsed mathtext, while the size and resolution stay the same.  A
    figure drawn here has the pixels of the same figure drawn on a new Figure
    (``tests/outputs/test_plots.py``).
    """

    def __init__(self) -> None:
        self._layouts: dict[int, tuple[Figure, list[Axes]]] = {}
        self._showing: tuple[Callable[..., Figure], Figure] | None = None

    def layout(self, rows: int) -> tuple[Figure, list[Axes]]:
        """Return the layout with `rows` panels, wiped (made on first use)."""
        if rows in self._layouts:
            wipe(*self._layouts[rows])
        else:
            self._layouts[rows] = blank_layout(rows)
        return self._layouts[rows]

    def show(self, draw: Callable[..., Figure]) -> Figure:
        """Return the figure `draw` draws, drawn here (again only if another was drawn since)."""
        if self._showing is None or self._showing[0] is not draw:
            self._showing = None  # a draw that fails leaves nothing to reuse
            self._showing = (draw, draw(sheet=self))
        return self._showing[1]


def figure_files(
    data: np.ndarray,
    labels: RunLabels,
    sign_change_times: list[float],
    formats: tuple[str, ...] = ("png",),
    dpi: float = 110.0,
    sheet: Sheet | None = None,
) -> dict[str, Callable[[], bytes]]:
    """Return every figure of a run in every requested format, by file name, to render.

    Nothing is drawn until a file's callable is called, so a caller can write
    each file as it is rendered (results first, figures after); called in
    order, each figure is drawn once for all its formats.

    Parameters
    ----------
    data : numpy structured array
    labels : RunLabels
    sign_change_times : list of float
    formats : tuple of str
        Any of :data:`FORMATS`.
    dpi : float
        Resolution of PNG files (and of any raster part of the others).
    sheet : Sheet, optional
        Where to draw (one already used keeps its caches); a new one by default.

    Returns
    -------
    dict of str to callable
        ``{"positions.png": render, ...}``, ``render()`` returning the file's bytes.
    """
    sheet = sheet if sheet is not None else Sheet()
    drawings = run_figures(data, labels, sign_change_times)
    return {name: partial(_render_on, sheet, drawings[stem], fmt, dpi)
            for name, (stem, fmt) in figure_file_names(formats).items()}  # fmt: skip


def _render_on(sheet: Sheet, draw: Callable[..., Figure], fmt: str, dpi: float) -> bytes:
    """Return the bytes of one figure, drawn on `sheet`, in one format."""
    return rendered(sheet.show(draw), fmt, dpi)


def rehearse(
    sheet: Sheet,
    columns: list[str],
    stop_time: float,
    labels: RunLabels,
    formats: tuple[str, ...],
    dpi: float,
    stop: Callable[[], bool],
) -> None:
    """Draw and save figures of made-up data once, so the run's figures find matplotlib warm.

    What the first figure of a process pays once (fonts, the mathtext parser,
    the file writers, the sheet's layouts and their renderers' text caches),
    paid by one figure of each layout (:data:`REHEARSED`); returns early,
    between two figures, once `stop()` says the results have come.

    Parameters
    ----------
    sheet : Sheet
        Where the run's figures will be drawn.
    columns : list of str
        The run's results columns, ``time`` first.
    stop_time : float
        End of the run's time axis.
    labels : RunLabels
    formats : tuple of str
    dpi : float
    stop : callable
    """
    drawings = run_figures(rehearsal_data(columns, stop_time), labels, [])
    for stem in REHEARSED:
        if stop():
            return
        fig = sheet.show(drawings[stem])
        for fmt in formats:
            rendered(fig, fmt, dpi)
