"""``check-gains`` says which kappa the controller covers and fails on a kappa it cannot."""

import json
from pathlib import Path

from helpers import PAPER, SCENARIOS
from helpers import main_output as run

from fmu_ctrl.cli.main import main

MIXED = SCENARIOS / "kappa_mixed_signs.json"
MIXED_REASON = (
    "plant.kappa = diag(1, -1) has a symmetric part of mixed signs: one Nussbaum gain cannot "
    'cover it; use controller.type "sign_switching_pid"'
)


def scenario(tmp_path: Path, plant: dict | None = None, controller: dict | None = None) -> Path:
    document = json.loads(PAPER.read_text())
    document["plant"].update(plant or {})
    if controller is not None:
        document["controller"] = controller
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps(document))
    return path


def test_the_paper_law_on_mixed_signs_fails_with_the_reason_in_one_line(capsys):
    status, out, _ = run(["check-gains", MIXED], capsys)
    assert status == 1
    assert f"                NOT covered: {MIXED_REASON}\n" in out
    assert "  FAIL  the controller covers the plant's control direction plant.kappa" in out
    assert out.endswith("result          a check FAILED\n")


def test_the_json_review_has_the_direction_and_its_check(capsys):
    status, out, _ = run(["check-gains", MIXED, "--json"], capsys)
    review = json.loads(out)
    assert status == 1 and review["passed"] is False
    assert [name for name, ok in review["checks"].items() if not ok] == ["controller_covers_kappa"]
    direction = review["direction"]
    assert direction["controller"] == "nussbaum_pid" and direction["covered"] is False
    assert direction["kappa"] == [[1.0, 0.0], [0.0, -1.0]] and direction["reason"] == MIXED_REASON
    assert direction["covers"].startswith("kappa whose symmetric part is definite")


def test_the_markdown_review_has_a_section_on_the_directions(tmp_path, capsys):
    report = tmp_path / "review.md"
    assert main(["check-gains", str(MIXED), "--report", str(report)]) == 1
    text = report.read_text()
    assert "## Control directions\n\n- nussbaum_pid covers kappa whose symmetric part" in text
    assert f"- NOT covered: {MIXED_REASON}\n" in text
    assert "| the controller covers the plant's control direction plant.kappa | **FAIL** |" in text


def test_a_definite_kappa_passes(tmp_path, capsys):
    path = scenario(tmp_path, {"kappa": [[-1.5, -0.2], [-0.1, -0.8]]})
    status, out, _ = run(["check-gains", path], capsys)
    assert status == 0
    assert "covered: plant.kappa = [[-1.5, -0.2], [-0.1, -0.8]] has a negative definite" in out
    assert "  PASS  the controller covers the plant's control direction plant.kappa" in out


def test_a_vendor_fmu_gets_the_note_and_no_check(tmp_path, capsys):
    (tmp_path / "vendor.fmu").write_bytes(b"not read by check-gains")
    path = scenario(tmp_path)
    document = json.loads(path.read_text())
    document["plant"] = {"fmu": "vendor.fmu"}
    document["design"] = {"inertia_range": [0.2, 4.0]}
    path.write_text(json.dumps(document))
    status, out, _ = run(["check-gains", path], capsys)
    assert status == 0 and "controller_covers" not in out
    assert (
        "                NOTE: kappa unknown to the review (a vendor FMU): mixed joint directions "
        "(a motor wired reversed, a gear mounted the other way) need the per-joint controller, "
        'controller.type "sign_switching_pid"\n'
    ) in out
    status, out, _ = run(["check-gains", path, "--json"], capsys)
    review = json.loads(out)
    assert review["direction"]["covered"] is None and review["direction"]["kappa"] is None
    assert "controller_covers_kappa" not in review["checks"]


def test_the_known_sign_pid_is_reviewed_with_its_told_signs(tmp_path, capsys):
    controller = {"type": "known_sign_pid", "gamma": 0.5, "gain": 200.0}
    path = scenario(tmp_path, {"kappa": [[1.0, 0.0], [0.0, -2.0]]}, controller)
    status, out, _ = run(["check-gains", path], capsys)
    assert status == 0
    assert "k_p = 200, k_i = 50, k_d = 200 [scenario controller (known_sign_pid: k_Delta" in out
    assert "covered: plant.kappa = diag(1, -2) fits the told signs D = diag(1, -1)" in out
    path = scenario(tmp_path, {"kappa": [[1.0, 0.0], [0.0, -2.0]]}, controller | {"direction": 1})
    status, out, _ = run(["check-gains", path], capsys)
    assert status == 1 and "NOT covered: plant.kappa = diag(1, -2) does not fit" in out


def test_computed_torque_has_no_gains_to_review(tmp_path, capsys):
    path = scenario(tmp_path, controller={"type": "computed_torque", "kp": 25.0, "kd": 10.0})
    status, out, err = run(["check-gains", path], capsys)
    assert status == 2 and out == "" and len(err.splitlines()) == 1
    assert "controller.type computed_torque has no linked PID gains to review" in err


def test_the_per_joint_controller_covers_mixed_signs(capsys):
    status, out, _ = run(["check-gains", SCENARIOS / "unknown_direction.json", "--json"], capsys)
    direction = json.loads(out)["direction"]
    assert status == 0 and direction["controller"] == "sign_switching_pid"
    assert direction["covered"] is True and "D = diag(1, -1)" in direction["reason"]
