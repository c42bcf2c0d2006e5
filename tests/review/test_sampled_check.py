"""``check-gains`` with a sampled period runs the scenario sampled and judges its K(t).

docs/design-review.md, "The scenario run sampled": the paper's gains at 1 ms
pass the polynomial and the window but diverge at about 1.85 s when run.
"""

import json
from types import SimpleNamespace

import numpy as np
import pytest
from helpers import ROOT

from fmu_ctrl.cli.main import main
from fmu_ctrl.review.sampled_check import SampledCheck, gain_guard_margin, gain_trace_verdict
from fmu_ctrl.review.text_report import sampled_run_lines

PAPER = ROOT / "scenarios" / "paper.json"
WINDOW = (1.5, 275.0)


def run(argv, capsys):
    status = main(["check-gains", *map(str, argv)])
    out, err = capsys.readouterr()
    return status, out, err


def test_paper_at_one_millisecond_fails_and_says_why(capsys):
    status, out, _ = run([PAPER, "--period", "1e-3", "--check-duration", "3"], capsys)
    assert status == 1
    failed = [line for line in out.splitlines() if "sampled window FAILED" in line]
    assert len(failed) == 1 and "the sampled run diverged at t = 1.8" in failed[0]
    assert "exceeded" in failed[0]
    assert "gain guard off" in out
    assert "FAIL  the scenario run sampled keeps K(t) in [K_min, K_max(h)]" in out


def test_paper_at_five_kilohertz_passes_over_its_first_two_seconds(capsys):
    status, out, _ = run([PAPER, "--period", "2e-4", "--check-duration", "2", "--json"], capsys)
    review = json.loads(out)
    sampled = review["sampled_run"]
    assert status == 0 and review["passed"] is True
    assert sampled["status"] == "ok" and sampled["end_time"] == pytest.approx(2.0)
    assert sampled["duration"] == 2.0 and sampled["failure"] == ""
    # K(0) = 0 and N(zeta) changes sign during the search: below K_min is allowed there.
    assert sampled["N_sign_changes"] >= 1 and 0.0 < sampled["search_end"] < 2.0


def test_gains_alone_cannot_be_checked_sampled(capsys):
    status, out, _ = run(["--gamma", "0.5", "--k-delta", "0.1", "--period", "1e-3"], capsys)
    assert status == 1
    assert "sampled window not checked: only gains given, no scenario to run" in out


def test_unlinked_gains_cannot_be_checked_sampled(capsys):
    status, out, _ = run([PAPER, "--kp", "3", "--ki", "2", "--kd", "1", "--period", "1e-3"], capsys)
    assert status == 1 and "sampled window not checked: unlinked gains" in out


def test_an_fmu_that_cannot_run_is_not_checked(tmp_path, capsys):
    document = json.loads(PAPER.read_text())
    (tmp_path / "vendor.fmu").write_bytes(b"not an FMU")
    document["plant"] = {"fmu": "vendor.fmu"}
    path = tmp_path / "vendor.json"
    path.write_text(json.dumps(document))
    status, out, _ = run([path, "--inertia", "0.2", "4", "--period", "1e-3"], capsys)
    assert status == 1
    line = next(x for x in out.splitlines() if "sampled window not checked" in x)
    assert "the scenario cannot run" in line and "vendor.fmu" in line


@pytest.mark.parametrize("value", ["0", "-1", "nan", "x"])
def test_bad_check_duration_is_bad_input(value, capsys):
    status, out, err = run([PAPER, "--period", "1e-3", f"--check-duration={value}"], capsys)
    assert status == 2 and out == "" and err.count("\n") == 1 and "--check-duration" in err


# ------------------------------------------------ the verdict on a K(t) trace


def trace(k: list[float], n: list[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return np.arange(len(k)) * 0.5, np.array(k), np.array(n)


def test_gain_above_k_max_fails_naming_the_time():
    verdict = gain_trace_verdict(*trace([0, 10, 300, 100], [1, 1, 1, 1]), WINDOW)
    assert verdict["first_above"] == 1.0 and verdict["peak"] == 300.0
    assert verdict["failure"].startswith("K(t) exceeds K_max(h) = 275 at t = 1 s")


def test_below_k_min_during_the_search_is_allowed():
    # N changes sign at t = 1 s (K passes through 0), then K settles in the window.
    verdict = gain_trace_verdict(*trace([0, 5, 0.1, 3, 50, 80], [1, 1, -1, -1, -1, -1]), WINDOW)
    assert verdict["failure"] == ""
    assert verdict["sign_changes"] == 1 and verdict["search_end"] == 1.0


def test_falling_below_k_min_after_the_search_fails():
    verdict = gain_trace_verdict(*trace([0, 5, 50, 1.0, 40], [1, 1, 1, 1, 1]), WINDOW)
    assert verdict["settled_below"] == 1.5
    assert verdict["failure"] == "K(t) falls below K_min = 1.5 at t = 1.5 s"


def test_never_reaching_k_min_fails():
    verdict = gain_trace_verdict(*trace([0, 0.5, 1.0], [1, 1, 1]), WINDOW)
    assert "has not reached K_min = 1.5" in verdict["failure"]


def test_an_empty_window_fails_whatever_k_does():
    verdict = gain_trace_verdict(*trace([0, 5], [1, 1]), (3.0, 2.0))
    assert "is empty" in verdict["failure"]


# --------------------------------------------------- the deployment's guard


def test_gain_guard_margin_is_read_from_the_deployment_block():
    def scenario(deployment):
        return SimpleNamespace(controller=SimpleNamespace(deployment=deployment))

    assert gain_guard_margin(scenario(None)) is None
    assert gain_guard_margin(scenario(SimpleNamespace(gain_guard_margin=None))) is None
    assert gain_guard_margin(scenario(SimpleNamespace(gain_guard_margin=0.5))) == 0.5
    assert gain_guard_margin(SimpleNamespace(controller=SimpleNamespace())) is None


def test_the_review_says_the_guard_enforces_the_window_and_with_which_margin():
    run = SampledCheck(1e-3, 20.0, (1.44, 274.771), "", status="ok", end_time=20.0, peak=137.0,
                     peak_time=3.0, guard_margin=0.5)  # fmt: skip
    lines = sampled_run_lines(run)
    assert any(
        "gain guard on: the window is enforced at run time" in x and "margin 0.5" in x
        and "137.386" in x
        for x in lines
    )  # fmt: skip
    assert lines[-1].startswith("K(t) stays in [1.44, 274.771]")


def review_json(argv, capsys) -> tuple[int, dict]:
    status, out, _ = run([*argv, "--json"], capsys)
    return status, json.loads(out)


def test_the_one_sample_delay_halves_k_max_and_fails_the_paper_at_1_ms(tmp_path, capsys):
    """Measured: over 1.5 s at 1 ms the paper passes (peak K 24.7 < K_max 275), with the delay
    K_max(h) is 137 and the run diverges at 1.46 s (the delay taken from the scenario's key)."""
    status, plain = review_json([PAPER, "--period", "1e-3", "--check-duration", "1.5"], capsys)
    assert status == 0 and plain["passed"] and plain["sampled"]["one_sample_delay"] is False
    doc = json.loads(PAPER.read_text())
    doc["simulation"] |= {"mode": "sampled", "period": 1e-3, "one_sample_delay": True}
    delayed_path = tmp_path / "delayed.json"
    delayed_path.write_text(json.dumps(doc))
    status, delayed = review_json([delayed_path, "--check-duration", "1.5"], capsys)
    assert status == 1 and not delayed["passed"]
    assert delayed["sources"]["delay"] == "scenario simulation.one_sample_delay"
    assert delayed["sampled"]["one_sample_delay"] is True
    ratio = delayed["sampled"]["K_max"] / plain["sampled"]["K_max"]
    assert 0.45 < ratio < 0.55  # the extra z^-1 roughly halves the sampled loop's bound
    run_ = delayed["sampled_run"]
    assert run_["status"] == "diverged" and run_["end_time"] < 1.5
    assert plain["sampled_run"]["status"] == "ok"


def test_one_sample_delay_flag_is_the_scenario_key():
    from fmu_ctrl.review.gains_request import design_request

    flagged = design_request(PAPER, period=1e-3, delay=True)
    plain = design_request(PAPER, period=1e-3)
    assert flagged.delay and flagged.sources["delay"] == "--one-sample-delay"
    assert not plain.delay and plain.sources["delay"].startswith("none")
