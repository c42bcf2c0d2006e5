"""The study's figures, as PNG bytes: Optuna's optimization history and parameter importances.

Drawn by :mod:`optuna.visualization.matplotlib`; the importances by Optuna's
default evaluator (PED-ANOVA, no scikit-learn), which needs at least two
parameters and a few complete trials: with fewer, that figure is not drawn.
"""

import warnings

import optuna

from fmu_ctrl.outputs.pyplot_files import plt, png_bytes


def figure_bytes(axes: object) -> bytes:
    """Return the figure of Optuna's `axes` as PNG bytes without the software tag, and close it."""
    figure = getattr(axes, "figure", None) or axes.flat[0].figure  # type: ignore[attr-defined]
    figure.set_size_inches(8.5, 4.5)
    figure.tight_layout()
    return png_bytes(figure)


def study_figures(study: optuna.Study) -> dict[str, bytes]:
    """Return ``optimization_history.png`` and, if it can be drawn, ``param_importances.png``."""
    from optuna.visualization.matplotlib import plot_optimization_history, plot_param_importances

    figures = {}
    with warnings.catch_warnings():  # the matplotlib backend is "experimental" in Optuna
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        history = plot_optimization_history(study)
        values = [t.value for t in study.trials if t.value is not None]
        if values and min(values) > 0 and max(values) > 100 * min(values):
            history.set_yscale("log")  # penalised trials would flatten the rest
        figures["optimization_history.png"] = figure_bytes(history)
        complete = study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
        if len(complete) >= 2 and len(complete[0].params) >= 2:
            try:
                axes = plot_param_importances(study)
            except (RuntimeError, ValueError):  # e.g. every trial has the same value
                plt.close("all")
            else:
                figures["param_importances.png"] = figure_bytes(axes)
    return figures
