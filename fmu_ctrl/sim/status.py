"""How a run ended: the status table, its exit codes, and the one place a loop's ending is mapped.

Both simulation loops, the isolation parent and the command line read a
run's ending from here, as scipy's ``integrate/_ivp`` reads its solvers'
ending from one ``MESSAGES`` table.  A loop body returns ``""`` when it
reached the stop time or the reason it stopped on a divergence limit, and
raises :class:`~fmu_ctrl.exceptions.SimulationError` when the plant or the
solver failed; :func:`loop_ending` turns that into a :class:`RunStatus` and a
message.
"""

from collections.abc import Callable
from enum import StrEnum

from fmu_ctrl.exceptions import SimulationError
from fmu_ctrl.isolation.heartbeat import WallTimeLimitReached

Progress = Callable[[float], None]

#: Exit status of ``fmu-ctrl`` for a finished run, an input error and an interrupt.
EXIT_OK, EXIT_FAILED, EXIT_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

#: The message of a run the user interrupted (Ctrl-C or SIGTERM).
INTERRUPTED_MESSAGE = "interrupted by the user"

#: How a run that stops on a limit says so, by the ``simulation.limits`` key: the one
#: wording for every loop (Python and C), formatted with the limit's value.
LIMIT_MESSAGES = {
    "max_abs_q": "|q| exceeded {:g} rad",
    "max_abs_u": "|u| exceeded {:g}",
    "max_zeta": "|zeta| exceeded {:g}",
    "max_wall_time": "wall-time limit of {:g} s reached",
}


def limit_message(key: str, limits: object) -> str:
    """Return the message of a run stopped on the limit `key` of `limits` (``Limits``)."""
    return LIMIT_MESSAGES[key].format(getattr(limits, key))


class RunStatus(StrEnum):
    """How a run ended; its value is the word written to summary.json.

    ``OK`` reached the stop time; ``DIVERGED`` stopped on a divergence or
    wall-time limit; ``FAILED`` stopped because the plant, the solver or the
    FMU process failed; ``INTERRUPTED`` was stopped by the user.  Every status
    but ``OK`` keeps the rows computed up to where it stopped.
    """

    OK = "ok"
    DIVERGED = "diverged"
    FAILED = "failed"
    INTERRUPTED = "interrupted"

    @property
    def exit_code(self) -> int:
        """The ``fmu-ctrl simulate`` exit status for a run that ended so."""
        return EXIT_CODES[self]


EXIT_CODES = {
    RunStatus.OK: EXIT_OK,
    RunStatus.DIVERGED: EXIT_FAILED,
    RunStatus.FAILED: EXIT_FAILED,
    RunStatus.INTERRUPTED: EXIT_INTERRUPTED,
}


def loop_ending(body: Callable[[], str]) -> tuple[RunStatus, str]:
    """Run a loop body and return how it ended.

    Parameters
    ----------
    body : callable
        Returns ``""`` when the run reached its stop time, else why it stopped
        on a limit; raises SimulationError when something failed.

    Returns
    -------
    status : RunStatus
    message : str
        ``""`` for ``OK``.
    """
    try:
        message = body()
    except KeyboardInterrupt:
        return RunStatus.INTERRUPTED, INTERRUPTED_MESSAGE
    except WallTimeLimitReached as exc:  # raised inside an FMU loop (fmu_ctrl.isolation.heartbeat)
        return RunStatus.DIVERGED, str(exc)
    except SimulationError as exc:
        return RunStatus.FAILED, str(exc)
    return (RunStatus.DIVERGED if message else RunStatus.OK), message
