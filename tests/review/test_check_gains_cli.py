"""``fmu-ctrl check-gains``: output, exit codes, reports, and the summary's gain window."""

import json
import os
import re
import subprocess
from pathlib import Path

import pytest
from helpers import PAPER, run_cli
from helpers import main_output as run

from fmu_ctrl.cli.main import main


def vendor_scenario(tmp_path: Path, design: dict | None = None) -> Path:
    document = json.loads(PAPER.read_text())
    (tmp_path / "vendor.fmu").write_bytes(b"not read by check-gains")
    document["plant"] = {"fmu": "vendor.fmu"}
    if design is not None:
        document["design"] = design
    path = tmp_path / "vendor.json"
    path.write_text(json.dumps(document))
    return path


def test_paper_scenario_passes_and_prints_every_section(capsys):
    status, out, _ = run(["check-gains", PAPER], capsys)
    assert status == 0
    assert "Hurwitz: yes" in out and "all checks pass" in out
    assert "K_min = 1.44065 (python-control, at m+); Routh m+ a0/a1 = 1.44065" in out
    assert "rise time 6.69843 s" in out and "overshoot 0 %" in out
    assert "sampled loop: not reviewed" in out


def test_json_has_the_same_numbers_and_the_window(capsys):
    status, out, _ = run(["check-gains", PAPER, "--period", "1e-3", "--json"], capsys)
    review = json.loads(out)
    # The polynomial and the window pass; the scenario run sampled at 1 ms does not.
    assert status == 1 and review["passed"] is False
    failed = [name for name, ok in review["checks"].items() if not ok]
    assert failed == ["sampled_run_within_window"]
    assert review["sampled_run"]["status"] == "diverged"
    assert review["closed_loop"]["K_min"] == pytest.approx(review["closed_loop"]["K_min_routh"])
    assert review["sampled"]["K_max"] == pytest.approx(2 * review["inertia_range"][0] / 1e-3, 1e-3)
    assert review["window"]["empty"] is False
    assert review["scenario"]["name"] == "paper"


@pytest.mark.parametrize(
    ("argv", "failed_check"),
    [
        (["--gamma", "-0.5", "--k-delta", "0.1"], "error_polynomial_hurwitz"),
        (["--kp", "1", "--ki", "0", "--kd", "1"], "closed_loop_stabilisable"),
        (["--gamma", "0.5", "--k-delta", "0.1", "--period", "0.5"], "gain_window_not_empty"),
        ([PAPER, "--period", "0.5"], "gain_window_not_empty"),
    ],
)
def test_a_failed_check_exits_1(argv, failed_check, capsys):
    status, out, _ = run(["check-gains", *argv, "--json"], capsys)
    assert status == 1
    review = json.loads(out)
    assert review["checks"][failed_check] is False and review["passed"] is False


def test_unlinked_gains_are_reviewed_with_a_note(capsys):
    status, out, _ = run(["check-gains", "--kp", "3", "--ki", "2", "--kd", "1"], capsys)
    assert status == 0
    assert "break the paper's linking" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        ([], "give a scenario"),
        (["--gamma", "0.5"], "give a scenario"),
        (["--gamma", "x", "--k-delta", "1"], "--gamma: not a number"),
        (["--gamma", "0.5", "--k-delta", "0"], "--k-delta finite and > 0"),
        (["--gamma", "nan", "--k-delta", "1"], "--gamma must be finite"),
        (["--kp", "1", "--ki", "1"], "go together"),
        (["--kp", "1", "--ki", "1", "--kd", "0"], "--kd > 0"),
        (["--kp", "1", "--ki", "1", "--kd", "1", "--gamma", "1"], "not both"),
        ([PAPER, "--inertia", "2", "1"], "0 < MMIN <= MMAX"),
        ([PAPER, "--inertia", "0", "1"], "0 < MMIN <= MMAX"),
        ([PAPER, "--period", "0"], "--period must be"),
        ([PAPER, "--period=-1e-3"], "--period must be"),
        (["no-such-scenario.json"], "no such file"),
    ],
)
def test_bad_input_exits_2_with_one_line(argv, message, capsys):
    status, out, err = run(["check-gains", *argv], capsys)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and message in err and err.startswith("fmu-ctrl: error: ")


def test_vendor_fmu_needs_an_inertia_range(tmp_path, capsys):
    status, _, err = run(["check-gains", vendor_scenario(tmp_path)], capsys)
    assert status == 2 and "give --inertia MMIN MMAX" in err
    status, out, _ = run(
        ["check-gains", vendor_scenario(tmp_path), "--inertia", "0.2", "4"], capsys
    )
    assert status == 0 and "[--inertia]" in out and "K_min = 1 " in out


def test_vendor_fmu_reads_design_inertia_range(tmp_path, capsys):
    path = vendor_scenario(tmp_path, {"inertia_range": [0.2, 4.0]})
    status, out, _ = run(["check-gains", path, "--json"], capsys)
    assert status == 0
    review = json.loads(out)
    assert review["inertia_range"] == [0.2, 4.0]
    assert review["sources"]["inertia"] == "scenario design.inertia_range"
    assert review["closed_loop"]["K_min"] == pytest.approx(4.0 * 0.5 / 2, rel=1e-9)


@pytest.mark.parametrize("design", [{"inertia_range": [4.0, 0.2]}, {"inertia_range": [0, 1]}])
def test_a_bad_design_inertia_range_is_a_scenario_error(tmp_path, design, capsys):
    status, _, err = run(["check-gains", vendor_scenario(tmp_path, design)], capsys)
    assert status == 2 and "design.inertia_range" in err


@pytest.mark.parametrize("period", [None, "1e-3"])
def test_two_reports_of_one_design_are_byte_identical(tmp_path, period, capsys):
    extra = ["--period", period] if period else []
    for name in ("a", "b"):
        report_path = tmp_path / name / "r.md"
        expected = 1 if period else 0  # the paper's run sampled at 1 ms diverges
        assert main(["check-gains", str(PAPER), *extra, "--report", str(report_path)]) == expected
    capsys.readouterr()
    if period is None:  # once from a process of its own: the hash is no per-process value
        review = subprocess_check_gains([PAPER, "--json"]).stdout
    else:
        assert main(["check-gains", str(PAPER), "--json"]) == 0
        review = capsys.readouterr().out
    digest = json.loads(review)["scenario"]
    files = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert files == ["r.md", "r_poles.png", "r_step.png"]
    for name in files:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    report = (tmp_path / "a" / "r.md").read_text()
    assert digest["content_hash"] in report and "# Design review: paper" in report
    assert "![pole map](r_poles.png)" in report and "![step response](r_step.png)" in report
    assert not re.search(r"\d{4}-\d{2}-\d{2}|\d{2}:\d{2}:\d{2}", report)  # no timestamps
    assert b"Software" not in (tmp_path / "a" / "r_poles.png").read_bytes()


def subprocess_check_gains(argv) -> subprocess.CompletedProcess:
    return run_cli("check-gains", *argv)


@pytest.mark.parametrize(
    ("argv", "status"),
    [([PAPER], 0), ([PAPER, "--period", "0.5"], 1), (["--gamma", "oops", "--k-delta", "1"], 2)],
)
def test_console_exit_status_and_no_traceback(argv, status):
    done = subprocess_check_gains(argv)
    assert done.returncode == status
    assert "Traceback" not in done.stderr


def test_simulate_summary_reports_the_gain_window(tmp_path, capsys):
    assert (
        main(["simulate", str(PAPER), "--out", str(tmp_path), "--stop-time", "3", "--quiet"]) == 0
    )
    window = json.loads((tmp_path / "summary.json").read_text())["gain_window"]
    assert window["K_min"] == pytest.approx(1.44065, rel=1e-5)
    assert window["K_max"] is None and window["fraction_above_K_max"] is None
    # K(0) = 0 (N(0) = 0) and K(t) reaches tens within 2 s: some, not all, time below K_min.
    assert 0.0 < window["fraction_below_K_min"] < 1.0
    header, *rows = (tmp_path / "results.csv").read_text().splitlines()
    k_eff = [float(r.split(",")[header.split(",").index('"K_eff"')]) for r in rows]
    assert min(k_eff) < window["K_min"] < max(k_eff)


def k_eff_csv(tmp_path: Path, peak: float) -> Path:
    """A results.csv with a K(t) ramping to `peak` at t = 10 s and back, 0.01 s apart."""
    t = [k / 100 for k in range(2001)]
    k = [peak * (1 - abs(x - 10) / 10) for x in t]
    path = tmp_path / f"results_{peak:g}.csv"
    rows = ['"time","zeta","K_eff"'] + [f"{a!r},0,{b!r}" for a, b in zip(t, k, strict=True)]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_recorded_gain_above_the_sampled_bound_fails(tmp_path, capsys):
    """K_max(1 ms) = 274.77 for the paper's arm; a run that reaches 400 leaves the window."""
    trace = k_eff_csv(tmp_path, 400.0)
    status, out, _ = run(["check-gains", str(PAPER), "--period", "1e-3", "--k-eff", str(trace)],
                         capsys)  # fmt: skip
    assert status == 1
    assert f"5. recorded gain K(t) of {trace}: peak 400 at t = 10 s" in out
    # K > 274.77 while |t - 10| < 3.13 s: 6.26 s of 20 s.
    assert "above K_max(h) = 274.771 for 31.3 % of the run, first at t = 6.87 s" in out
    assert "FAIL  the recorded gain K(t) stays below K_max(h)" in out


def test_recorded_gain_inside_the_window_passes(tmp_path, capsys):
    trace = k_eff_csv(tmp_path, 200.0)
    argv = ["check-gains", str(PAPER), "--period", "1e-3", "--k-eff", str(trace), "--json"]
    status, out, _ = run(argv, capsys)
    review = json.loads(out)
    assert review["checks"]["recorded_gain_within_window"] is True
    assert status == 1 and review["checks"]["sampled_run_within_window"] is False
    assert review["recorded_gain"]["peak"] == pytest.approx(200.0)
    assert review["recorded_gain"]["fraction_above_K_max"] == 0.0


def test_recorded_gain_without_a_period_has_no_upper_bound(tmp_path, capsys):
    status, out, _ = run(["check-gains", str(PAPER), "--k-eff", str(k_eff_csv(tmp_path, 1e4))],
                         capsys)  # fmt: skip
    assert status == 0 and "no upper bound without a period" in out


@pytest.mark.parametrize(
    ("content", "message"),
    [(None, "no such file"), ('"time","q[1]"\n0,1\n0.1,2\n', "no K_eff column")],
)
def test_bad_recorded_gain_file_exits_2(tmp_path, content, message, capsys):
    path = tmp_path / "r.csv"
    if content is not None:
        path.write_text(content)
    status, _, err = run(["check-gains", str(PAPER), "--k-eff", str(path)], capsys)
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1


@pytest.mark.skipif(not os.access("/proc/self/pagemap", os.R_OK), reason="no /proc/self/pagemap")
def test_k_eff_reads_a_bounded_amount_of_a_file_that_never_ends(capsys, monkeypatch):
    """/proc/self/pagemap is a regular file of size 0 that reads on for gigabytes."""
    import fmu_ctrl.review.gains_request as gains_request

    monkeypatch.setattr(gains_request, "MAX_RESULTS_BYTES", 1 << 20)
    status, _, err = run(["check-gains", str(PAPER), "--k-eff", "/proc/self/pagemap"], capsys)
    assert status == 2 and len(err.strip().splitlines()) == 1
    assert err == (
        "fmu-ctrl: error: /proc/self/pagemap: larger than 1 MiB (--k-eff takes a results.csv)\n"
    )
