"""``fmu-ctrl tune --dask``: trials on a 2-worker Dask cluster are the local ones."""

from helpers import run_cli
from helpers.tune_cases import study_csv, tune_file

from fmu_ctrl.cli.main import main
from fmu_ctrl.sweep.dask_cluster import DaskExecutor
from fmu_ctrl.sweep.executor import LocalExecutor


def test_study_on_dask_gives_the_local_trials(tmp_path, dask_cluster):
    path = tune_file(tmp_path)
    local = study_csv(path, tmp_path / "local", LocalExecutor(2))
    executor = DaskExecutor(dask_cluster)
    try:
        assert study_csv(path, tmp_path / "dask", executor) == local
    finally:
        executor.close()


def test_tune_command_on_dask_writes_the_study(tmp_path, dask_cluster, capsys):
    path = tune_file(tmp_path, trials=2)
    done = run_cli("tune", path, "-o", tmp_path / "out", "--dask", dask_cluster, "--quiet")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "trials.csv").read_text().count(",complete,") == 2
    # The refusal in this process: a second CLI process would import optuna again for it.
    assert main(["tune", str(path), "--dask", dask_cluster, "--workers", "2"]) == 2
