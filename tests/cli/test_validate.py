"""``fmu-ctrl validate`` on the corpus of bad scenarios in ``tests/data/bad_scenarios/``.

``expected.json`` maps each file to the exact line the command prints for it,
with the path relative to the repository root, as a user typing
``fmu-ctrl validate tests/data/bad_scenarios/NN_name.json`` from there sees it.
"""

import json

import pytest
from helpers import PAPER, ROOT, run_cli

from fmu_ctrl.cli.main import main

CORPUS = ROOT / "tests" / "data" / "bad_scenarios"
EXPECTED: dict[str, str] = json.loads((CORPUS / "expected.json").read_text("utf-8"))


def test_the_corpus_is_complete():
    files = sorted(p.name for p in CORPUS.glob("*.json") if p.name != "expected.json")
    assert len(files) >= 30
    assert files == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_scenario_gives_its_exact_line_and_status_2(name, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    assert main(["validate", f"tests/data/bad_scenarios/{name}"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == EXPECTED[name] + "\n"


def test_validate_as_a_process_prints_one_line_per_file_and_no_traceback():
    names = sorted(EXPECTED)
    proc = run_cli(
        "validate", "scenarios/paper.json", *(f"tests/data/bad_scenarios/{n}" for n in names),
        cwd=ROOT,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stdout == "scenarios/paper.json: ok\n"
    assert proc.stderr.splitlines() == [EXPECTED[n] for n in names]


@pytest.mark.parametrize("name", ["paper.json", "paper_kappa_neg.json", "kappa_mixed_signs.json"])
def test_shipped_scenarios_validate(name, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    assert main(["validate", f"scenarios/{name}"]) == 0
    assert capsys.readouterr().out == f"scenarios/{name}: ok\n"


def test_validate_checks_the_fmu_archive_without_extracting(tmp_path, capsys):
    (tmp_path / "plant.fmu").write_text("not a zip")
    doc = json.loads(PAPER.read_text())
    doc["plant"]["fmu"] = "plant.fmu"
    scenario = tmp_path / "vendor.json"
    scenario.write_text(json.dumps(doc))
    assert main(["validate", str(scenario)]) == 2
    assert capsys.readouterr().err == (
        f"fmu-ctrl: error: {tmp_path / 'plant.fmu'}: not a usable FMU: "
        "not a zip archive (File is not a zip file)\n"
    )


def test_a_raised_limit_lets_validate_pass_what_it_refused(capsys):
    """The bound is a rule with a way out: --max-memory (or simulation.limits.max_memory_mib)."""
    path = CORPUS / "54_output_interval_1e-9.json"
    assert main(["validate", str(path)]) == 2
    assert main(["validate", str(path), "--max-memory", "1e8"]) == 0
    assert capsys.readouterr().out == f"{path}: ok\n"


@pytest.mark.parametrize(
    ("flags", "sampled", "line"),
    [
        pytest.param(["--stop-time", "1e18"], False, "--stop-time: the run needs about",
                     id="stop-time-1e18"),
        pytest.param(["--stop-time", "0.0001"], True,
                     "simulation.period: is longer than --stop-time", id="sampled-below-period"),
        pytest.param(["--stop-time", "1.0005"], True,
                     "--stop-time: must be a whole multiple of simulation.period 0.001",
                     id="sampled-not-a-multiple"),
    ],
)  # fmt: skip
def test_a_stop_time_override_meets_the_same_rules_in_validate_and_simulate(
    tmp_path, capsys, flags, sampled, line
):
    doc = json.loads((CORPUS / "49_wall_time_limit_zero.json").read_text())
    doc["simulation"]["limits"] = {}
    doc["output"] = {"directory": str(tmp_path / "results")}
    if sampled:
        doc["simulation"].update(mode="sampled", period=0.001, output_interval=0.001)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    for command in (["validate"], ["simulate", "--quiet"]):
        assert main([*command, str(path), *flags]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"fmu-ctrl: error: {path}: {line}"), err
        assert err.count("\n") == 1
    assert not (tmp_path / "results").exists()  # refused before anything ran
