"""Which control directions kappa each controller covers (analysis/direction_coverage.py)."""

import itertools

import numpy as np
import pytest

from fmu_ctrl.analysis.direction_coverage import covered, positive_definite_with
from fmu_ctrl.exceptions import InputError

DEFINITE = [
    np.eye(2),
    -np.eye(2),
    np.array([[2.0, 0.3], [0.2, 1.5]]),
    -np.array([[1.5, 0.2], [0.1, 0.8]]),
    np.array([[1.0, 0.9], [-0.9, 1.0]]),  # a large skew part leaves the symmetric part alone
]


def diagonal_patterns(n: int, seed: int) -> list[np.ndarray]:
    """Every diagonal sign pattern of n joints, with random magnitudes in [0.5, 2]."""
    rng = np.random.default_rng(seed)
    return [
        np.diag(np.array(signs) * rng.uniform(0.5, 2.0, n))
        for signs in itertools.product((1, -1), repeat=n)
    ]


@pytest.mark.parametrize("kappa", DEFINITE)
def test_the_paper_law_covers_definite_kappa(kappa):
    assert covered(kappa, "nussbaum_pid").covered


def test_the_paper_law_does_not_cover_mixed_signs_and_says_why_in_one_line():
    coverage = covered([[1.0, 0.0], [0.0, -1.0]], "nussbaum_pid", name="plant.kappa")
    assert not coverage.covered
    assert coverage.reason == (
        "plant.kappa = diag(1, -1) has a symmetric part of mixed signs: one Nussbaum gain "
        'cannot cover it; use controller.type "sign_switching_pid"'
    )


def test_the_paper_law_names_no_remedy_the_per_joint_controller_lacks():
    coverage = covered([[0.0, 1.0], [1.0, 0.0]], "nussbaum_pid")
    assert not coverage.covered and "sign_switching_pid" not in coverage.reason
    assert "no per-joint sign covers it either" in coverage.reason


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_a_per_joint_sign_covers_every_diagonal_pattern(n):
    for kappa in diagonal_patterns(n, seed=n):
        assert covered(kappa, "sign_switching_pid").covered, kappa
        mixed = len(set(np.sign(np.diag(kappa)))) == 2
        assert covered(kappa, "nussbaum_pid").covered is not mixed, kappa


@pytest.mark.parametrize("kappa", DEFINITE)
def test_a_per_joint_sign_covers_every_definite_kappa(kappa):
    assert covered(kappa, "sign_switching_pid").covered


def test_a_per_joint_sign_covers_diagonally_dominant_kappa_of_any_signs():
    # Dominant by rows and by columns, diagonal signs (+, -, +): indefinite symmetric part.
    kappa = np.array([[2.0, 0.6, -0.5], [0.4, -1.5, 0.3], [-0.7, 0.5, 1.8]])
    assert not covered(kappa, "nussbaum_pid").covered
    assert covered(kappa, "sign_switching_pid").covered


@pytest.mark.parametrize(
    "kappa", [[[0.0, 1.0], [1.0, 0.0]], [[1.0, 3.0], [0.0, -1.0]], [[1.0, 0.0], [0.0, 0.0]]]
)
def test_a_per_joint_sign_does_not_cover_every_kappa(kappa):
    assert not covered(kappa, "sign_switching_pid").covered


@pytest.mark.parametrize("n", [2, 3, 4])
def test_the_one_candidate_sign_pattern_decides_as_the_search_over_all_of_them(n):
    # A positive definite kappa D has a positive diagonal, so D = diag(sign kappa_ii) is the
    # only candidate; the search over the 2^n patterns must agree on random kappa.
    rng = np.random.default_rng(100 + n)
    found = 0
    for _ in range(400):
        kappa = rng.normal(size=(n, n)) + np.diag(rng.choice([-3.0, 3.0], n))
        searched = any(
            positive_definite_with(kappa, signs) for signs in itertools.product((1, -1), repeat=n)
        )
        assert covered(kappa, "sign_switching_pid").covered is searched, kappa
        found += searched
    assert 0 < found < 400  # both answers occur: the comparison is not vacuous


def test_the_known_sign_pid_covers_what_it_was_told():
    kappa = [[1.0, 0.0], [0.0, -2.0]]
    assert covered(kappa, "known_sign_pid", (1, -1)).covered
    assert covered(kappa, "known_sign_pid", [1, -1]).covered
    wrong = covered(kappa, "known_sign_pid", 1)
    assert not wrong.covered and "does not fit the told signs D = diag(1, 1)" in wrong.reason
    assert covered(DEFINITE[3], "known_sign_pid", -1).covered
    assert not covered(DEFINITE[3], "known_sign_pid", 1).covered


def test_computed_torque_covers_every_invertible_kappa():
    assert covered([[0.0, 1.0], [1.0, 0.0]], "computed_torque").covered
    assert not covered([[1.0, 2.0], [2.0, 4.0]], "computed_torque").covered


@pytest.mark.parametrize(
    ("kappa", "kind", "direction", "message"),
    [
        ([[1.0]], "pid", None, "no direction coverage for controller.type 'pid'"),
        ([[1.0, 0.0]], "nussbaum_pid", None, "kappa must be a square matrix"),
        ([[1.0, 0.0], [0.0, 1.0]], "known_sign_pid", None, "needs the signs it was told"),
        ([[1.0, 0.0], [0.0, 1.0]], "known_sign_pid", [1], "does not fit 2 joints"),
        ([[1.0, 0.0], [0.0, 1.0]], "known_sign_pid", [1, 0], "does not fit 2 joints"),
    ],
)
def test_what_it_cannot_judge_is_an_input_error(kappa, kind, direction, message):
    with pytest.raises(InputError, match=message):
        covered(kappa, kind, direction)
