"""Whole chunks of the sampled closed loop in C (``controller_fmu/src/npid_loop.c``).

One foreign call runs many control steps: the plant FMU's ``fmi2GetReal``,
``fmi2SetReal`` and ``fmi2DoStep`` (or, for a model-exchange plant, the
period integrated over its ``fmi2GetDerivatives`` by ``held_dopri5.c`` as
:class:`fmu_ctrl.sim.sampled.HeldInputIntegration` integrates it) called
through the function pointers that
:func:`fmu_ctrl.fmu.raw_fmi.loop_handover` hands over, the compiled
controller's sample (``npid_sample``, ``ssw_sample``, ``kps_sample`` or ``ct_sample``), the velocity
estimator, the results rows written into a buffer and every per-step limit
check.  The Python side empties the buffer into the recorder and does what
needs Python between chunks (the wall-time limit, the watchdog's beats,
progress, a pending interrupt).  Each column of a row is copied from an
address computed here from the results layout's column names, so no
position is written down twice.
"""

from __future__ import annotations

import ctypes
from ctypes import POINTER, c_long, c_uint, c_void_p

from fmu_ctrl.compiled.controller import CompiledController, doubles, typed_function
from fmu_ctrl.compiled.layout import Doubles, term_offsets
from fmu_ctrl.compiled.mirrors import BEAT, LOOP_EVENTS, HeldDopri5, NpidLoop
from fmu_ctrl.fmu.raw_fmi import LoopHandover

#: Events returned by ``npid_loop_run`` (``NPID_LOOP_*`` in ``npid_loop.h``, LOOP_EVENTS' order).
(CHUNK_DONE, FINISHED, ROW_LIMIT, COMMAND, NONFINITE, GET_FAILED, SET_FAILED, STEP_FAILED,
 STOPPED, MODEL_FAILED, INTEGRATION_FAILED, MODEL_ASKED) = range(len(LOOP_EVENTS))  # fmt: skip
#: Velocity estimators in C (``NPID_MEASURED`` ...), by the scenario's kind.
ESTIMATORS = {None: 0, "backward_difference": 1, "filtered_derivative": 2}
#: Steps of the first chunk; then each chunk is sized to take about CHUNK_SECONDS.
FIRST_CHUNK, CHUNK_SECONDS, MAX_CHUNK = 64, 0.005, 1 << 20
#: The beat callback's calls are kept about this far apart (at most MAX_BEAT_EVERY doSteps).
BEAT_SECONDS, MAX_BEAT_EVERY = 0.001, 4096
#: Rows the buffer holds; a chunk stops early when it is full.
ROW_CAPACITY = 1024


def address(array: ctypes.Array, index: int = 0) -> int:
    """Return the address of ``array[index]`` (a double)."""
    return ctypes.addressof(array) + 8 * index


def column_addresses(names: list[str], sources: dict[str, int]) -> ctypes.Array:
    """Return the address of each column's value, in the order of `names`.

    Raises
    ------
    KeyError
        Naming a column the loop has no source for.
    """
    return (c_void_p * len(names))(*(sources[name] for name in names))


class ChunkLoop:
    """The C loop over one open plant and one compiled controller.

    Parameters
    ----------
    handover : LoopHandover
        The plant's functions, instance and buffers (from :mod:`fmu_ctrl.fmu.raw_fmi`).
    compiled : CompiledController
        The controller, already reading from and writing to the plant's buffers.
    grid : dict
        ``period``, ``substeps``, ``total`` (the last step's index), ``record_every``.
    estimator : tuple of (str or None, float)
        The estimator's kind and the filter's decay (0 without a filter).
    """

    def __init__(
        self,
        handover: LoopHandover,
        compiled: CompiledController,
        grid: dict,
        estimator: tuple[str | None, float],
    ) -> None:
        h, n = handover, compiled.joints
        kind, decay = estimator
        self.q_previous, self.qd_estimate = doubles(n), doubles(n)
        sample, sampler, advance = compiled.handover()
        self.handover, self._compiled = h, compiled  # C points into both
        self.loop = NpidLoop(
            component=h.component, get_real=h.get_real, set_real=h.set_real, do_step=h.do_step,
            vr_y=ctypes.cast(h.vr_y, POINTER(c_uint)), n_y=h.n_y.value,
            y=ctypes.cast(h.y, Doubles), vr_u=ctypes.cast(h.vr_u, POINTER(c_uint)),
            n_u=h.n_u.value, u=ctypes.cast(h.u, Doubles), torques=int(h.torques is not None),
            sample=sample, sampler=sampler, advance=advance, joints=n,
            estimator=ESTIMATORS[kind], decay=decay, q_previous=self.q_previous,
            qd_estimate=self.qd_estimate, period=grid["period"],
            step=grid["period"] / grid["substeps"], substeps=grid["substeps"],
            total=grid["total"], record_every=grid["record_every"], set_time=h.set_time,
            set_states=h.set_states, get_derivatives=h.get_derivatives,
            completed_step=h.completed_step,
        )  # fmt: skip
        self._run = typed_function("npid_loop_run", NpidLoop, c_long)

    def sources(self, compiled: CompiledController, handover: LoopHandover) -> dict[str, int]:
        """Return the address each results column is copied from, by column name."""
        loop, n = self.loop, compiled.joints
        sources = {"time": ctypes.addressof(loop) + NpidLoop.t.offset}
        offsets = term_offsets(n, compiled.own_columns)
        sources |= {name: address(compiled.terms, i) for name, i in offsets.items()}
        estimated = bool(loop.estimator)
        for i in range(n):
            sources[f"q[{i + 1}]"] = address(handover.y, i)
            qd = address(self.qd_estimate, i) if estimated else address(handover.y, n + i)
            sources[f"qd[{i + 1}]"] = qd
            if handover.torques is not None:
                sources[f"tau[{i + 1}]"] = address(handover.y, handover.torques + i)
        return sources | compiled.deployment_sources()

    def set_rows(self, names: list[str], sources: dict[str, int], limits: tuple) -> None:
        """Give the loop its row layout and the row limits.

        Parameters
        ----------
        names : list of str
            The results columns in order.
        sources : dict
            :meth:`sources`.
        limits : tuple
            The columns of ``q[1]``, ``u[1]`` and ``zeta``, and max |q|, max |u|, max |zeta|.
        """
        loop = self.loop
        self._columns = column_addresses(names, sources)
        self.rows = doubles(ROW_CAPACITY * len(names))
        loop.columns = ctypes.cast(self._columns, POINTER(c_void_p))
        loop.n_columns, loop.rows, loop.capacity = len(names), self.rows, ROW_CAPACITY
        (loop.q_column, loop.u_column, loop.zeta_column, loop.max_abs_q, loop.max_abs_u,
         loop.max_zeta) = limits  # fmt: skip

    def set_disturbance(self, times: list[float], values: list[float]) -> None:
        """Have the loop hand the FMU ``u + tau_d(t)`` (``npid_loop.h``, the disturbance fields).

        The controller then writes u into a buffer of its own, and C writes u + tau_d
        into the plant's input buffer before each fmi2SetReal.

        Parameters
        ----------
        times, values : list of float
            The table's k times and its k x n values row by row (TableDisturbance's).
        """
        loop, command = self.loop, doubles(self._compiled.joints)
        self._compiled.write_to(command)
        self._disturbance = (doubles(times), doubles(values), command)  # C points into them
        loop.disturbance_times, loop.disturbance_values = self._disturbance[:2]
        loop.u_plant, loop.u = loop.u, ctypes.cast(command, Doubles)
        loop.disturbance_rows, loop.t_input = len(times), 0.0

    def integrate_model(self, states: list[float], settings: dict[str, float]) -> None:
        """Have the loop integrate a model-exchange plant over each period (``held_dopri5.h``).

        Parameters
        ----------
        states : list of float
            The plant's continuous states at the first sample.
        settings : dict
            ``rtol``, ``atol``, ``first_step``, ``max_steps``
            (:meth:`fmu_ctrl.sim.sampled.HeldInputIntegration.settings`).
        """
        n = len(states)
        self._states, self._work = doubles(states), doubles(10 * n)  # C points into both
        self.integrator = HeldDopri5(n=n, work=ctypes.cast(self._work, Doubles), **settings)
        self.loop.integrator = ctypes.pointer(self.integrator)
        self.loop.x = ctypes.cast(self._states, Doubles)

    @property
    def rhs_evaluations(self) -> int:
        """Return the right-hand sides the model-exchange integration evaluated so far."""
        return self.integrator.evaluations

    def start_estimator(self, q0: list[float]) -> None:
        """Start the estimator at rest at the positions `q0`."""
        self.q_previous[:] = q0

    def run(self, k_end: int) -> int:
        """Run steps up to `k_end` (exclusive) or the first event; return the event."""
        return self._run(ctypes.byref(self.loop), k_end)

    def take_rows(self) -> list[list[float]]:
        """Return the rows written since the last call, and empty the buffer."""
        width, count = self.loop.n_columns, self.loop.count
        rows = [self.rows[i * width : (i + 1) * width] for i in range(count)]
        self.loop.count = 0
        return rows

    def take_beat_calls(self) -> int:
        """Return the calls (doSteps, or derivatives and step ends) not yet told to the beat."""
        calls, self.loop.since_beat = self.loop.since_beat, 0
        return calls

    def set_beat(self, beat: object) -> None:
        """Have C call ``beat(calls)`` after fmi2DoStep calls (every ``beat_every``: 1 at first)."""
        self._beat = BEAT(beat)  # kept alive while C may call it
        self.loop.beat, self.loop.beat_every = self._beat, 1


def next_chunk(chunk: int, seconds: float) -> int:
    """Return the next chunk's steps, doubled or halved toward CHUNK_SECONDS (never the results)."""
    if seconds < 0.5 * CHUNK_SECONDS:
        return min(2 * chunk, MAX_CHUNK)
    if seconds > 2.0 * CHUNK_SECONDS:
        return max(chunk // 2, 1)
    return chunk
