"""The design review's figures: a pole map and the error filter's step response."""

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from fmu_ctrl.outputs.pyplot_files import plt, png_bytes
from fmu_ctrl.review.gain_review import GainReview
from fmu_ctrl.review.stability import PoleLocus

FIGURE_SIZE = (7.0, 4.0)


def draw_locus(ax: Axes, locus: PoleLocus, label: str) -> None:
    """Draw a root locus as points coloured by log10 K."""
    poles = np.array(locus.poles)
    colours = np.repeat(np.log10(locus.gains), poles.shape[1])
    ax.scatter(poles.real.ravel(), poles.imag.ravel(), c=colours, s=4, cmap="viridis", label=label)


def pole_map(review: GainReview) -> Figure:
    """Return the pole map: s-plane (continuous loop at m+), and z-plane when sampled.

    Parameters
    ----------
    review : GainReview

    Returns
    -------
    matplotlib.figure.Figure
    """
    sampled = review.sampled_locus is not None
    fig, axes = plt.subplots(
        1, 2 if sampled else 1, figsize=FIGURE_SIZE, layout="constrained", squeeze=False
    )
    s_plane = axes[0][0]
    roots = np.array(review.polynomial.roots)
    s_plane.plot(roots.real, roots.imag, "kx", markersize=9, label="error polynomial roots")
    if review.continuous_locus is not None:
        draw_locus(s_plane, review.continuous_locus, "closed loop, K/K_min in [0.1, 100]")
        at_min = np.array(review.continuous_locus.poles[np.argmin(
            np.abs(np.log(np.array(review.continuous_locus.gains) / review.continuous.k_min))
        )])  # fmt: skip
        s_plane.plot(at_min.real, at_min.imag, "r+", markersize=9, label="K = K_min")
    s_plane.axvline(0.0, color="k", linewidth=0.6)
    # One real pole leaves for -K/m as K grows; frame the roots and the crossing instead.
    scale = 3.0 * max(float(np.max(np.abs(roots))), 1e-12)
    s_plane.set_xlim(-scale, 0.3 * scale)
    s_plane.set_ylim(-scale, scale)
    s_plane.set_xlabel("Re s [1/s]")
    s_plane.set_ylabel("Im s [1/s]")
    s_plane.set_title(f"s-plane, m+ = {review.inertia_range[1]:.4g}")
    s_plane.grid(True, alpha=0.3)
    s_plane.legend(loc="best", fontsize="small")
    if sampled:
        draw_z_plane(axes[0][1], review)
    return fig


def draw_z_plane(ax: Axes, review: GainReview) -> None:
    """Draw the sampled loop's locus at m- with the unit circle."""
    locus = review.sampled_locus
    assert locus is not None  # the caller checked
    angle = np.linspace(0.0, 2.0 * np.pi, 361)
    ax.plot(np.cos(angle), np.sin(angle), "k-", linewidth=0.6)
    draw_locus(ax, locus, "closed loop, K/K_max in [0.001, 1.5]")
    at_max = np.array(locus.poles[int(np.argmin(np.abs(np.array(locus.gains) - review.window[1])))])
    ax.plot(at_max.real, at_max.imag, "r+", markersize=9, label="K = K_max(h)")
    ax.set_xlabel("Re z")
    ax.set_ylabel("Im z")
    ax.set_title(f"z-plane, m- = {locus.inertia:.4g}, h = {locus.period:.4g} s")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower left", fontsize="small")


def step_figure(review: GainReview) -> Figure:
    """Return the error filter's step response with its rise and settling times marked."""
    step = review.step
    assert step is not None  # drawn only for a Hurwitz error polynomial
    fig, ax = plt.subplots(figsize=FIGURE_SIZE, layout="constrained")
    final = step.response[-1]
    ax.plot(step.time, step.response, color="C0")
    # step_info's rise time is a duration (10 % to 90 %), its settling time an instant (2 %).
    for level in (0.1, 0.9):
        ax.axhline(level * final, color="C1", linestyle=":", linewidth=0.8)
    ax.plot(
        [], [], color="C1", linestyle=":", label=f"10 %, 90 %: rise time {step.rise_time:.4g} s"
    )
    ax.axhspan(0.98 * final, 1.02 * final, color="C2", alpha=0.15)
    ax.axvline(
        step.settling_time,
        color="C2",
        linestyle="--",
        label=f"settling (2 %) {step.settling_time:.4g} s",
    )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("response")
    ax.set_title(r"Step response of $k_i / (k_d s^2 + k_p s + k_i)$")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right")
    return fig


def review_figures(review: GainReview) -> dict[str, bytes]:
    """Return the review's figures as PNG bytes: ``"poles"``, and ``"step"`` when Hurwitz.

    Parameters
    ----------
    review : GainReview

    Returns
    -------
    dict of str to bytes
    """
    figures = {"poles": png_bytes(pole_map(review))}
    if review.step is not None:
        figures["step"] = png_bytes(step_figure(review))
    return figures
