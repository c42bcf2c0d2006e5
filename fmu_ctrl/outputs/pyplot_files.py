"""The one pyplot set-up of the review, sweep and tune figures: Agg, PNG bytes without a date.

The run's own figures (:mod:`fmu_ctrl.outputs.plots`) draw on bare Figures
and need no pyplot; the others use pyplot (and Optuna's plots need it), so
the backend is chosen here, once, before pyplot is imported: files only, no
display, the same pixels on every machine.
"""

import io

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402 - after choosing the file backend
from matplotlib.figure import Figure  # noqa: E402

__all__ = ["DPI", "plt", "png_bytes"]

#: Resolution of the PNG figures [dots per inch].
DPI = 110


def png_bytes(fig: Figure, dpi: int = DPI) -> bytes:
    """Return `fig` as PNG bytes without the software tag (no version in the file), and close it."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return buffer.getvalue()
