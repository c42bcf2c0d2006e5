"""The numbers behind a run's figures, without matplotlib: file names, symlog axes, rehearsal data.

:mod:`fmu_ctrl.outputs.plots` draws; this module decides what it needs that is
plain arithmetic, so that the figure worker can name the files and the tests
can check the axis choices without importing matplotlib.
"""

import math

import numpy as np

#: The figures of a run, by file stem, in the order they are written.
FIGURE_STEMS = ("positions", "velocities", "tracking_error", "psi", "nn_weights", "control",
                "nussbaum")  # fmt: skip
FORMATS = ("png", "svg", "pdf")
#: Metadata that would make two renderings of the same run differ (dates, versions).
STABLE_METADATA = {
    "png": {"Software": None},
    "svg": {"Date": None, "Creator": None},
    "pdf": {"CreationDate": None, "Creator": None, "Producer": None},
}
#: zlib level of PNG files: 1 costs a fifth of the default 6 for files about 10 % larger.
PNG_COMPRESS_LEVEL = 1
#: u is drawn on a symmetric-log axis when its peak exceeds this multiple of its
#: 90th percentile: the initial spike then no longer flattens the rest.
SPIKE_RATIO = 10.0


def spike_threshold(values: np.ndarray) -> float | None:
    """Return a linear range for a symlog axis when a spike dwarfs the rest, else None."""
    magnitude = np.abs(values[np.isfinite(values)])
    if magnitude.size == 0:
        return None
    typical = float(np.percentile(magnitude, 90))
    if typical > 0.0 and magnitude.max() > SPIKE_RATIO * typical:
        return typical
    return None


def symlog_ticks(threshold: float, values: np.ndarray) -> list[float]:
    """Return ticks for a symlog axis: 0, the linear range's ends, and decades beyond it."""
    peak = float(np.max(np.abs(values[np.isfinite(values)])))
    first = math.floor(math.log10(threshold)) + 1
    decades = [10.0**k for k in range(first, math.ceil(math.log10(peak)) + 1)]
    # A decade closer than a factor 3 to the linear range's end would crowd its label.
    decades = [d for d in decades if d > 3.0 * threshold]
    positive = [float(f"{threshold:.3g}"), *decades]
    return [-v for v in reversed(positive)] + [0.0] + positive


def figure_file_names(formats: tuple[str, ...]) -> dict[str, tuple[str, str]]:
    """Return the figure files of a run in writing order: ``{"positions.png": (stem, format)}``."""
    return {f"{stem}.{fmt}": (stem, fmt) for stem in FIGURE_STEMS for fmt in formats}


def rehearsal_data(columns: list[str], stop_time: float, samples: int = 50) -> np.ndarray:
    """Return made-up results with a run's columns over [0, stop_time], to rehearse on.

    Smooth and positive, so every panel (the log one too) has something to
    draw; the time axis, and so its ticks, is the run's.
    """
    data = np.zeros(samples, dtype=[(name, float) for name in columns])
    data["time"] = np.linspace(0.0, stop_time, samples)
    for k, name in enumerate(columns[1:]):
        data[name] = 1.5 + np.cos(data["time"] + k)
    return data
