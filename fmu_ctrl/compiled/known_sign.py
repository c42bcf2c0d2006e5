"""The known-sign PID baseline compiled from ``controller_fmu/src``, called through ctypes.

``kps_sampler.c`` is :class:`fmu_ctrl.controllers.baselines.KnownSignPID` with its
per-joint signs, in the same order of operations, and does one sample of the
sampled loop in one foreign call (reference, command, limit checks, Euler
step), so a sweep that compares the Nussbaum PID with this baseline runs both
on the compiled path.  Its terms array has the Nussbaum PID's layout, so the
results rows are placed from the same description.
"""

from __future__ import annotations

from fmu_ctrl.compiled.controller import CompiledController, doubles
from fmu_ctrl.compiled.mirrors import KpsSampler
from fmu_ctrl.compiled.switching import reference_parameters
from fmu_ctrl.controllers.baselines import KnownSignPID
from fmu_ctrl.controllers.reference import Reference


class CompiledKnownSignPID(CompiledController):
    """A sampled known-sign PID in C: the interface of :class:`CompiledController`.

    Takes the arguments of :class:`CompiledController` with a :class:`KnownSignPID`;
    a baseline has no deployment layer (`deployment` must be None).
    """

    sample_function, sampler_type, deploys = "kps_sample", KpsSampler, False

    def law_fields(self, controller: KnownSignPID, reference: Reference) -> tuple:
        """Return gamma, K, the signs and the reference (``KpsSampler`` after ``io``)."""
        reference_c, self._arrays = reference_parameters(reference)
        self._arrays["directions"] = doubles([float(d) for d in controller.directions])
        return controller.gamma, controller.gain, self._arrays["directions"], reference_c
