"""The run figures' content: stop marker, scenario name, units, symlog for a spike (issue 15)."""

import numpy as np

from fmu_ctrl.outputs.plots import (
    FIGURE_STEMS,
    RunLabels,
    Sheet,
    figure_files,
    rehearse,
    rendered,
    run_figures,
)

NAMES = ["time", "q_d[1]", "q[1]", "qd_d[1]", "qd[1]", "e[1]", "Psi[1]", "u[1]", "zeta", "N",
         "psi_hat_norm"]  # fmt: skip


def results(u: np.ndarray) -> np.ndarray:
    data = np.zeros(len(u), dtype=[(n, float) for n in NAMES])
    data["time"] = np.linspace(0.0, 1.0, len(u))
    data["u[1]"] = u
    data["e[1]"] = np.exp(-data["time"])
    data["Psi[1]"] = np.sin(data["time"])
    return data


def texts(fig) -> list[str]:
    return [t.get_text() for t in fig.texts]


def test_a_diverged_run_is_marked_and_named_on_every_figure():
    labels = RunLabels("my_run", status="diverged", end_time=0.5, command_unit="kN.m")
    for stem, draw in run_figures(results(np.ones(20)), labels, []).items():
        fig = draw()
        assert "scenario my_run" in texts(fig), stem
        assert "diverged: last sample at t = 0.5 s" in texts(fig), stem
        for ax in fig.axes:
            assert any(list(line.get_xdata()) == [0.5, 0.5] for line in ax.lines), stem


def test_a_finished_run_has_no_stop_marker():
    fig = run_figures(results(np.ones(20)), RunLabels("ok_run"), [])["positions"]()
    assert not any("last sample" in t for t in texts(fig))


def test_command_axis_has_the_mapping_unit_and_goes_symlog_only_for_a_spike():
    labels = RunLabels("r", command_unit="0.001 kN.m")
    smooth = run_figures(results(np.sin(np.linspace(0, 6, 200))), labels, [])["control"]()
    assert smooth.axes[0].get_yscale() == "linear"
    assert smooth.axes[0].get_ylabel() == "u [0.001 kN.m]"
    u = np.sin(np.linspace(0, 6, 200))
    u[3] = 1000.0  # the initial spike of the paper's run, 1046 N m against tens
    spiky = run_figures(results(u), labels, [])["control"]()
    assert spiky.axes[0].get_yscale() == "symlog"


def test_tracking_error_has_a_linear_and_a_log_panel():
    fig = run_figures(results(np.ones(20)), RunLabels("r"), [])["tracking_error"]()
    assert [ax.get_yscale() for ax in fig.axes] == ["linear", "log"]
    assert [ax.get_ylabel() for ax in fig.axes] == ["e [rad]", "|e| [rad]"]


def test_rendering_is_deterministic_in_every_format():
    data = results(np.ones(20))
    for fmt in ("png", "svg", "pdf"):
        a, b = (rendered(run_figures(data, RunLabels("r"), [])["control"](), fmt, 40)
                for _ in range(2))  # fmt: skip
        assert a == b, fmt


def test_figure_files_names_every_figure_in_every_format():
    files = figure_files(results(np.ones(5)), RunLabels("r"), [], ("svg", "pdf"), 20)
    stems = {"positions", "velocities", "tracking_error", "psi", "nn_weights", "control",
             "nussbaum"}  # fmt: skip
    assert set(files) == {f"{s}.{f}" for s in stems for f in ("svg", "pdf")}
    assert files["control.svg"]().startswith(b"<?xml") and files["control.pdf"]()[:4] == b"%PDF"


def test_figure_stems_are_the_figures_in_their_order():
    assert tuple(run_figures(results(np.ones(5)), RunLabels("r"), [])) == FIGURE_STEMS


def test_a_figure_drawn_on_a_used_sheet_is_the_figure_drawn_alone():
    """The sheet wipes and reuses its layouts: no trace of the figure before may stay.

    Forward then backward, so each figure follows its neighbours of the same
    layout both ways: symlog after linear and back, log after linear and
    back, a legend after none, a run marked stopped after one that was not.
    """
    u = np.sin(np.linspace(0, 6, 20)) * np.r_[1000.0, np.ones(19)]  # a spike: symlog u, Psi
    data = results(u)
    stopped, finished = RunLabels("r", status="failed", end_time=0.5), RunLabels("r")
    alone = {
        (stem, labels.status): figure_files(data, labels, [0.2], dpi=20)[f"{stem}.png"]()
        for stem, labels in [*((s, stopped) for s in FIGURE_STEMS), ("psi", finished)]
    }
    order = [*FIGURE_STEMS, *reversed(FIGURE_STEMS)]
    sheet = Sheet()
    rehearse(sheet, list(data.dtype.names), 3.0, RunLabels("other"), ("png",), 20, lambda: False)
    for stem, labels in [*((s, stopped) for s in order), ("psi", finished)]:
        drawn = figure_files(data, labels, [0.2], dpi=20, sheet=sheet)[f"{stem}.png"]()
        assert drawn == alone[stem, labels.status], (stem, labels.status)


def test_the_rehearsal_draws_one_figure_per_layout_and_stops_between_two(monkeypatch):
    import fmu_ctrl.outputs.plots as plots

    drawn: list[str] = []

    def title_of(fig, fmt, dpi) -> None:
        drawn.append(fig._suptitle.get_text())

    monkeypatch.setattr(plots, "rendered", title_of)
    columns = list(results(np.ones(5)).dtype.names)
    rehearse(Sheet(), columns, 1.0, RunLabels("r"), ("png",), 20, lambda: False)
    assert len(set(drawn)) == len(drawn) == len(plots.REHEARSED), drawn
    drawn.clear()
    rehearse(Sheet(), columns, 1.0, RunLabels("r"), ("png",), 20, lambda: len(drawn) == 1)
    assert len(drawn) == 1  # the results came: no second figure
