"""The run figures' layout: no two texts overlap, and the deployment layer's signals are drawn.

Every figure is drawn in its most crowded state: a long scenario name, a run
that diverged (the red marker's text), u and Psi spiky enough for the symlog
note, and the deployment layer's columns (the control figure then has a second
panel of flags).  Every text of the figure (title, subtitle lines, notes) and
every axes' title must have a bounding box that meets no other and stays inside
the figure.
"""

import itertools

import numpy as np
import pytest

from fmu_ctrl.outputs.plots import FIGURE_STEMS, RunLabels, Sheet, figure_files, run_figures

JOINTS = 2


def deployed_results(samples: int = 200) -> np.ndarray:
    """Return made-up results of a deployed two-joint run with spikes in u and Psi."""
    per_joint = ["q_d", "q", "qd_d", "qd", "e", "Psi", "u", "u_cmd", "u_at_limit"]
    names = ["time", *(f"{p}[{i}]" for p in per_joint for i in range(1, JOINTS + 1))]
    names += ["zeta", "N", "psi_hat_norm", "guard_active", "K_applied"]
    data = np.zeros(samples, dtype=[(n, float) for n in names])
    t = data["time"] = np.linspace(0.0, 5.0, samples)
    for i in range(1, JOINTS + 1):
        data[f"u_cmd[{i}]"] = np.sin(i * t) * 20.0
        data[f"u_cmd[{i}]"][3] = 2000.0
        data[f"u[{i}]"] = np.clip(data[f"u_cmd[{i}]"], -150.0, 150.0)
        data[f"u_at_limit[{i}]"] = np.abs(data[f"u_cmd[{i}]"]) > 150.0
        data[f"Psi[{i}]"] = np.sin(t) * np.r_[500.0, np.ones(samples - 1)]
        data[f"e[{i}]"] = np.exp(-t) + 1e-3
    data["guard_active"] = t > 4.0
    data["zeta"], data["N"], data["psi_hat_norm"] = t, np.cos(t), t
    return data


LABELS = RunLabels("unknown_direction_deployed_sweep_7", status="diverged", end_time=4.2,
                   command_unit="N.m")  # fmt: skip


def text_boxes(fig) -> list[tuple[str, object]]:
    """Return (text, display bounding box) of every non-empty figure text and axes title."""
    renderer = fig.canvas.get_renderer()
    texts = [t for t in fig.texts if t.get_text()]
    texts += [ax.title for ax in fig.axes if ax.get_title()]
    return [(t.get_text(), t.get_window_extent(renderer)) for t in texts]


@pytest.mark.parametrize("stem", FIGURE_STEMS)
def test_no_two_texts_of_a_figure_overlap(stem):
    fig = run_figures(deployed_results(), LABELS, [1.0, 2.0])[stem]()
    fig.canvas.draw()
    boxes = text_boxes(fig)
    assert len(boxes) >= 3, boxes  # title, scenario, stop marker at least
    for (a, box_a), (b, box_b) in itertools.combinations(boxes, 2):
        assert not box_a.overlaps(box_b), f"{stem}: {a!r} overlaps {b!r}"
    width, height = fig.canvas.get_width_height()
    for text, box in boxes:
        assert box.x0 >= 0 and box.x1 <= width and box.y0 >= 0 and box.y1 <= height, text
    # Nor does a subtitle line reach into the panels.
    top = max(ax.get_window_extent(fig.canvas.get_renderer()).y1 for ax in fig.axes)
    assert all(box.y0 >= top for _, box in boxes), stem


def test_the_deployed_control_figure_shows_the_command_before_the_limits_and_the_flags():
    fig = run_figures(deployed_results(), LABELS, [])["control"]()
    top, flags = fig.axes
    assert top.get_ylabel() == "u [N.m]" and top.get_yscale() == "symlog"
    styles = {line.get_label(): line.get_linestyle() for line in top.lines if line.get_label()}
    assert styles["$u$$_1$"] == "-" and styles[r"$u_{\mathrm{cmd}}$$_1$"] == ":"
    assert [t.get_text() for t in flags.get_yticklabels()] == ["K guard", "limit $u_1$",
                                                                "limit $u_2$"]  # fmt: skip
    guard = flags.lines[0].get_ydata()
    assert guard.min() == 0.0 and guard.max() == pytest.approx(0.8)  # 0/1 steps, row 0


def test_without_the_deployment_layer_the_control_figure_has_one_panel():
    data = deployed_results()
    plain = data[[n for n in data.dtype.names if not n.startswith(("u_cmd", "u_at", "guard"))]]
    assert len(run_figures(plain, LABELS, [])["control"]().axes) == 1


def test_a_deployed_figure_drawn_on_a_used_sheet_is_the_figure_drawn_alone():
    data = deployed_results(40)
    alone = {s: figure_files(data, LABELS, [1.0], dpi=20)[f"{s}.png"]() for s in FIGURE_STEMS}
    sheet = Sheet()
    for stem in [*FIGURE_STEMS, *reversed(FIGURE_STEMS)]:
        assert (
            figure_files(data, LABELS, [1.0], dpi=20, sheet=sheet)[f"{stem}.png"]() == alone[stem]
        )
