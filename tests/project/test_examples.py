"""examples/paper.ipynb runs, so it cannot rot (issue 23): nbclient on an ipykernel kernel."""

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_paper_notebook_runs(monkeypatch):
    monkeypatch.setenv("FMU_CTRL_EXAMPLE_STOP_TIME", "2")  # the paper's 20 s, shortened
    notebook = nbformat.read(EXAMPLES / "paper.ipynb", as_version=4)
    client = nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(EXAMPLES)}})  # fmt: skip
    client.execute()
    outputs = ["".join(o.get("text", "") for o in cell.get("outputs", []))
               for cell in notebook.cells if cell.cell_type == "code"]  # fmt: skip
    text = "\n".join(outputs)
    assert "ok at t = 2.0 s; 201 rows" in text
    assert "controller.gamma: 0 is less than or equal to the minimum of 0" in text
    assert "gamma 0.5 [" in text and "gamma 1.0 [" in text
    figures = [o for cell in notebook.cells for o in cell.get("outputs", [])
               if "image/png" in o.get("data", {})]  # fmt: skip
    assert len(figures) == 1  # the user's own matplotlib drew it inline
