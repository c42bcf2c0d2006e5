"""The sweep format's diagonal-signs kappa family, and sweep (d) (d_mixed_signs.json)."""

import itertools
import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from helpers.sweep_cases import PAPER, sweep, write

from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.scenario.baseline_config import baseline_from_document
from fmu_ctrl.sweep.axes import diagonal_sign_pattern
from fmu_ctrl.sweep.file import load_sweep

ROOT = Path(__file__).resolve().parents[2]
THREE_LINK = ROOT / "scenarios" / "three_link.json"
SWEEP_D = ROOT / "scenarios" / "sweeps" / "d_mixed_signs.json"


def family_sweep(tmp_path: Path, spec: dict, samples: int, base: Path = PAPER, **extra) -> Path:
    document = {
        "base": str(base),
        "axes": [{"path": "plant.kappa", "name": "kappa", "random_kappa": spec}],
        "samples": samples,
        "seed": 5,
    } | extra
    return write(tmp_path / f"family_{samples}.json", document)


def kappas(path: Path) -> list[np.ndarray]:
    runs = sorted(load_sweep(path).runs, key=lambda r: r.labels["sample"])
    return [np.array(r.document["plant"]["kappa"]) for r in runs]


def signs(kappa: np.ndarray) -> tuple[int, ...]:
    return tuple(int(s) for s in np.sign(np.diag(kappa)))


@pytest.mark.parametrize("base", [PAPER, THREE_LINK])
def test_each_cycles_through_every_pattern_with_magnitudes_in_the_range(tmp_path, base):
    spec = {"diagonal_signs": "each", "magnitudes": [0.5, 2.0]}
    drawn = kappas(family_sweep(tmp_path, spec, 16, base))
    n = len(drawn[0])
    patterns = list(itertools.product((1, -1), repeat=n))
    assert [signs(k) for k in drawn] == [patterns[s % len(patterns)] for s in range(16)]
    for kappa in drawn:
        assert np.array_equal(kappa, np.diag(np.diag(kappa)))  # diagonal
        assert np.all((np.abs(np.diag(kappa)) >= 0.5) & (np.abs(np.diag(kappa)) <= 2.0))
    assert len({tuple(np.abs(np.diag(k))) for k in drawn}) == 16  # magnitudes drawn per sample


def test_mixed_leaves_out_the_uniform_patterns(tmp_path):
    drawn = kappas(family_sweep(tmp_path, {"diagonal_signs": "mixed"}, 8, THREE_LINK))
    mixed = [p for p in itertools.product((1, -1), repeat=3) if len(set(p)) == 2]
    assert len(mixed) == 6
    assert [signs(k) for k in drawn] == [mixed[s % 6] for s in range(8)]


def test_any_draws_the_pattern_and_a_latin_hypercube_stratifies_it(tmp_path):
    spec = {"diagonal_signs": "any"}
    drawn = kappas(family_sweep(tmp_path, spec, 40, sampling="latin_hypercube"))
    assert Counter(signs(k) for k in drawn) == {p: 10 for p in itertools.product((1, -1), repeat=2)}
    random = [signs(k) for k in kappas(family_sweep(tmp_path, spec, 40))]
    assert len(set(random)) == 4 and random[:8] != [signs(k) for k in drawn[:8]]


@pytest.mark.parametrize("family", ["each", "mixed", "any"])
def test_monte_carlo_draws_are_a_prefix(tmp_path, family):
    spec = {"diagonal_signs": family}
    short = kappas(family_sweep(tmp_path, spec, 5))
    long = kappas(family_sweep(tmp_path, spec, 12))
    assert all(np.array_equal(a, b) for a, b in zip(short, long[:5], strict=True))


def test_mixed_needs_two_joints():
    with pytest.raises(ScenarioError, match=r"s.json: axes\[0\].path: .*mixed needs at least 2"):
        diagonal_sign_pattern(1, "mixed", 0.3, 0, ("s.json", "axes[0].path"))


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({}, "axes[0].random_kappa: give exactly one of definite, diagonal_signs"),
        ({"definite": "either", "diagonal_signs": "each"}, "give exactly one of definite"),
        ({"diagonal_signs": "each", "eigenvalues": [0.5, 2.0]},
         "axes[0].random_kappa.eigenvalues: not a key of the diagonal_signs family"),
        ({"definite": "positive", "magnitudes": [0.5, 2.0]},
         "axes[0].random_kappa.magnitudes: not a key of the definite family"),
        ({"diagonal_signs": "each", "magnitudes": [2.0, 0.5]},
         "axes[0].random_kappa.magnitudes: must be [low, high]"),
        ({"diagonal_signs": "some"}, "axes[0].random_kappa.diagonal_signs: 'some' is not one of"),
        ({"diagonal_signs": "each", "magnitudes": [0.0, 1.0]}, "random_kappa.magnitudes[0]"),
    ],
)  # fmt: skip
def test_a_bad_family_is_one_line_and_exit_2(tmp_path, capsys, spec, message):
    path = family_sweep(tmp_path, spec, 4)
    assert sweep(path, tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and message in err, err


def test_sweep_d_runs_the_three_controllers_on_every_pattern_for_60_s():
    d = load_sweep(SWEEP_D)
    document = json.loads(SWEEP_D.read_text())
    assert document["samples"] >= 24 and d.sampling == "monte_carlo"
    labels = ["nussbaum_pid", "known_sign_pid", "sign_switching_pid"]
    assert document["axes"][0]["labels"] == labels
    paper = json.loads(PAPER.read_text())
    assert document["axes"][0]["values"][0] == paper["controller"]
    # The per-joint controller is the recommended block, unchanged (not tuned to this sweep).
    recommended = json.loads((PAPER.parent / "unknown_direction.json").read_text())
    assert document["axes"][0]["values"][2] == recommended["controller"]
    assert len(d.runs) == 3 * document["samples"]
    patterns = Counter()
    for run in d.runs:
        scenario = run.document
        assert scenario["simulation"]["stop_time"] == 60.0
        assert scenario["simulation"]["mode"] == "continuous"
        kappa = np.array(scenario["plant"]["kappa"])
        if run.labels["controller"] == "known_sign_pid":
            # Told each sample's signs by the default-from-kappa rule: no direction given.
            assert "direction" not in scenario["controller"]
            told = baseline_from_document(scenario).direction
            assert (told if isinstance(told, tuple) else (told, told)) == signs(kappa)
            patterns[signs(kappa)] += 1
    assert set(patterns.values()) == {document["samples"] // 4}  # each pattern equally often
    assert len(patterns) == 4
