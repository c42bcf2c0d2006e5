"""``output.plant_variables`` and ``output.formats: ["mat"]`` (issue 23, item 4)."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import scipy.io

import fmu_ctrl
from fmu_ctrl.cli.main import main
from fmu_ctrl.outputs.mat import text_columns

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.json"
RECORDED = ["der(q[1])", "energy", "der(qd[2])"]
SHORT = {"simulation.stop_time": 0.1, "output.plant_variables": RECORDED}
SAMPLED = {"simulation.mode": "sampled", "simulation.period": 0.001}


@pytest.mark.parametrize(
    "settings",
    [
        {"simulation.controller_implementation": "python"},
        {"simulation.controller_implementation": "compiled"},
        SAMPLED | {"simulation.controller_implementation": "python"},
        SAMPLED | {"simulation.controller_implementation": "compiled"},
        SAMPLED | {"plant.interface": "co_simulation"},
        SAMPLED | {"controller.deployment": {"u_max": 50.0}},
    ],
    ids=["continuous", "continuous-compiled", "sampled", "sampled-compiled", "co-simulation",
         "deployed"],
)  # fmt: skip
def test_plant_variables_are_the_last_columns_read_at_each_row(settings):
    result = fmu_ctrl.simulate(PAPER, overrides=SHORT | settings)
    data = result.data
    assert result.status == "ok" and len(data) == 11
    assert list(data.dtype.names[-3:]) == RECORDED
    # der(q[1]) is q_dot[1] of the state the row describes: read at that instant, exactly.
    assert np.array_equal(data["der(q[1])"], data["qd[1]"])
    assert np.all(data["energy"] > 0) and np.ptp(data["energy"]) > 0


def test_an_isolated_run_records_them_too(tmp_path):
    flags = ["--set", f"output.plant_variables={json.dumps(RECORDED)}", "--set",
             "simulation.stop_time=0.1", "--set", "output.figures=false"]  # fmt: skip
    assert main(["simulate", str(PAPER), *flags, "--isolate", "-o", str(tmp_path), "--quiet"]) == 0
    with (tmp_path / "results.csv").open() as handle:
        header = next(csv.reader(handle))
    assert header[-3:] == RECORDED


@pytest.mark.parametrize(
    ("names", "message"),
    [
        (["nope"], "output.plant_variables[0]: no variable 'nope'"),
        (["energy", "tau[2]"], "output.plant_variables[1]: 'tau[2]' is a results column already"),
        (["energy", "energy"], "output.plant_variables: ["),
    ],
)
def test_a_bad_plant_variable_is_refused_by_validate(capsys, names, message):
    flag = f"output.plant_variables={json.dumps(names)}"
    assert main(["validate", str(PAPER), "--set", flag]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], np.array(rows[1:], dtype=np.float64)


@pytest.fixture(scope="module")
def mat_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("mat")
    flags = ["--set", 'output.formats=["csv", "mat"]', "--set", "output.figures=false",
             "--set", f"output.plant_variables={json.dumps(RECORDED)}",
             "--set", "simulation.stop_time=0.5"]  # fmt: skip
    assert main(["simulate", str(PAPER), *flags, "-o", str(out), "--quiet"]) == 0
    return out


def test_dymat_reads_back_results_csv(mat_run):
    dymat = pytest.importorskip("DyMat")
    header, values = read_csv(mat_run / "results.csv")
    result = dymat.DyMatFile(str(mat_run / "results.mat"))
    assert sorted(result.names()) == sorted(header[1:])
    times, name, description = result.abscissa(2)
    assert (name, description) == ("time", "Time [s]")
    assert np.array_equal(times, values[:, 0])
    for j, column in enumerate(header[1:], start=1):
        assert np.array_equal(result.data(column), values[:, j]), column
    assert result.description("q[1]") == "Joint angle q [rad]"


def test_scipy_reads_the_dymola_layout(mat_run):
    header, values = read_csv(mat_run / "results.csv")
    mat = scipy.io.loadmat(mat_run / "results.mat", chars_as_strings=False)
    aclass = ["".join(row).rstrip() for row in mat["Aclass"]]
    assert aclass == ["Atrajectory", "1.1", "", "binTrans"]
    names = ["".join(column).rstrip() for column in mat["name"].T]
    assert names == header
    info = mat["dataInfo"]
    assert info.dtype == np.int32 and info.shape == (4, len(header))
    assert info[:, 0].tolist() == [0, 1, 0, -1] and info[:, 1].tolist() == [2, 2, 0, -1]
    assert np.array_equal(mat["data_2"].T, values)
    assert mat["data_1"].tolist() == [[0.0, 0.5]]


def test_mat_alone_writes_no_csv(tmp_path):
    flags = ["--set", 'output.formats=["mat"]', "--set", "output.figures=false",
             "--set", "simulation.stop_time=0.05"]  # fmt: skip
    assert main(["simulate", str(PAPER), *flags, "-o", str(tmp_path), "--quiet"]) == 0
    assert (tmp_path / "results.mat").is_file() and not (tmp_path / "results.csv").exists()


def test_text_columns_are_contiguous_and_padded():
    matrix = text_columns(["time", "q[1]", "psi_hat_norm"])
    assert matrix.shape == (12, 3) and matrix.flags["C_CONTIGUOUS"]
    assert ["".join(c) for c in matrix.T] == ["time        ", "q[1]        ", "psi_hat_norm"]
