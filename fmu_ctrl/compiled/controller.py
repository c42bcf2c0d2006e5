"""The Nussbaum PID compiled from ``controller_fmu/src``, called through ctypes.

The C equations (``nussbaum_pid.c``) are the same as :mod:`fmu_ctrl.controllers.nussbaum_pid`
in the same order of operations, and ``npid_deployment.c`` those of the
deployment layer (:mod:`fmu_ctrl.controllers.deployment`); ``npid_sampler.c`` does one
sample of the sampled loop in one foreign call: reference, command (the law's
or the layer's), limit checks and the step of the controller's state.  The
shared library is compiled with the system C compiler and cached under
``controller_fmu/build/`` keyed by a hash of its sources and flags, as the
plant FMU is.  The Python controller
stays the readable reference; the tests hold this one to it at 1e-12.
"""

from __future__ import annotations

import ctypes
import hashlib
import math
import os
import tempfile
from ctypes import POINTER, byref, c_double, c_int, c_long
from pathlib import Path
from typing import Any

import numpy as np

from fmu_ctrl.builtin.build import build_platform
from fmu_ctrl.builtin.c_sources import controller_sources, read_sources
from fmu_ctrl.builtin.compile import CFLAGS, LIBS, build_once, compile_command, run_compiler
from fmu_ctrl.compiled.deployment import deployment_parameters
from fmu_ctrl.compiled.layout import Doubles, scratch_size, terms_size
from fmu_ctrl.compiled.mirrors import (
    NUSSBAUM_NUMBERS,
    NpidDeployment,
    NpidDeploymentState,
    NpidParameters,
    NpidSampler,
    NpidSamplerIo,
    NpidTable,
    check_mirrors,
)
from fmu_ctrl.controllers.deployment import (
    BoundCounts,
    Deployment,
    bounds_summary,
    deployment_column_names,
)
from fmu_ctrl.controllers.nussbaum import NUSSBAUM_FUNCTIONS
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.controllers.reference import Reference, TableReference
from fmu_ctrl.exceptions import BuildError
from fmu_ctrl.files import replace_file

#: The equations (shared with the controller FMU) and the sampler glue.
EQUATION_SOURCES = ("npid_deployment.c", "npid_deployment.h", "nussbaum_pid.c", "nussbaum_pid.h",
                    "npid_table.c", "npid_table.h")  # fmt: skip
SAMPLER_SOURCES = ("npid_sampler.c", "npid_sampler.h")
#: The continuous-time law of continuous mode (fmu_ctrl/sim/continuous_compiled.py).
LAW_SOURCES = ("npid_law.c", "npid_law.h")
#: The baselines' samplers (fmu_ctrl/compiled/known_sign.py, computed_torque.py).
BASELINE_SOURCES = ("kps_sampler.c", "kps_sampler.h", "ct_sampler.c", "ct_sampler.h")
#: Whole chunks of the sampled loop (fmu_ctrl/compiled/loop.py).
LOOP_SOURCES = ("npid_loop.c", "npid_loop.h", "held_dopri5.c", "held_dopri5.h")
#: The sign-switching PID's equations and its sampler glue (fmu_ctrl/compiled/switching.py).
SWITCHING_EQUATION_SOURCES = ("sign_switching.c", "sign_switching.h", "switching_deployment.c",
                              "switching_deployment.h")  # fmt: skip
SWITCHING_SAMPLER_SOURCES = ("ssw_sampler.c", "ssw_sampler.h")


#: Return codes of the samplers (``npid_sampler_run``).
OK, NONFINITE_MEASUREMENT, U_EXCEEDED, ZETA_EXCEEDED = 0, 1, 2, 3


def source_files() -> list[Path]:
    """Return the C files the shared library is built from, sorted by name."""
    src = controller_sources().src
    names = (*EQUATION_SOURCES, *SAMPLER_SOURCES, *LAW_SOURCES, *SWITCHING_EQUATION_SOURCES,
             *SWITCHING_SAMPLER_SOURCES, *BASELINE_SOURCES, *LOOP_SOURCES)  # fmt: skip
    return sorted(src / name for name in names)


def _source_hash() -> str:
    """SHA-256 over the flags and every source (name and bytes, length-prefixed)."""
    digest = hashlib.sha256(" ".join(CFLAGS + LIBS).encode())
    for path, data in read_sources(source_files()).items():
        for chunk in (path.name.encode(), data):
            digest.update(len(chunk).to_bytes(8, "little"))
            digest.update(chunk)
    return digest.hexdigest()


#: This process's checked libraries, by the signature of their sources (:func:`library_path`).
_CHECKED: dict[tuple, Path] = {}
#: The source files' paths, by their folder (:func:`source_files` sorts Paths: slower than a stat).
_SOURCE_NAMES: dict[Path, tuple[str, ...]] = {}


def sources_signature() -> tuple:
    """Return each source's path, size and modification time (empty if one is missing)."""
    folder = controller_sources().src
    if folder not in _SOURCE_NAMES:
        _SOURCE_NAMES[folder] = tuple(map(str, source_files()))
    try:
        return tuple((name, s.st_size, s.st_mtime_ns) for name in _SOURCE_NAMES[folder]
                     for s in [os.stat(name)])  # fmt: skip
    except OSError:
        return ()


def library_path() -> Path:
    """Return the path of the compiled controller library, building it if needed.

    Checked once per process while the sources stay as they were: hashing
    them and checking the mirrors took a few ms a call, three calls a run
    (a sweep worker's runs, issue 25).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    BuildError
        If there is no C compiler or compilation fails.
    """
    signature = sources_signature()
    known = _CHECKED.get(signature)
    if known is not None and known.is_file():
        return known
    _, suffix = build_platform()
    sources = controller_sources()
    target = sources.build / f"libnussbaum_pid-{_source_hash()[:12]}{suffix}"
    build_once(target, _compile_library)
    check_mirrors(sources.src, target.parent)  # cached: the compiler runs once per change
    if signature:
        _CHECKED[signature] = target
    return target


def _compile_library(target: Path) -> None:
    """Compile the sources into `target` (the one compile pipeline, fmu_ctrl.builtin.compile)."""
    sources = [p for p in source_files() if p.suffix == ".c"]
    with tempfile.TemporaryDirectory(prefix="fmu-ctrl-controller-") as tmp:
        library = Path(tmp) / target.name
        run_compiler("the controller", compile_command(sources, library))
        replace_file(target, library.read_bytes())


def compiler_available() -> bool:
    """Return whether the compiled controller can be had (built now or cached)."""
    try:
        library_path()
    except BuildError:
        return False
    return True


_LIBRARIES: dict[Path, ctypes.CDLL] = {}


def load_library() -> ctypes.CDLL:
    """Return the loaded controller library (loaded once per process).

    Raises
    ------
    BuildError
        If the library cannot be built or a mirror or constant differs from C.
    """
    path = library_path()
    if path not in _LIBRARIES:
        _LIBRARIES[path] = ctypes.CDLL(str(path))
    return _LIBRARIES[path]


def typed_function(name: str, mirror: type[ctypes.Structure], *more: Any) -> Any:
    """Return the library's function `name`, typed ``(mirror *, *more) -> int``.

    Raises
    ------
    BuildError
        If the library cannot be built or a mirror or constant differs from C.
    """
    function = getattr(load_library(), name)
    function.argtypes, function.restype = [POINTER(mirror), *more], c_int
    return function


def doubles(values: list[float] | int) -> ctypes.Array:
    """Return a new ctypes double array holding `values` (or that many zeros)."""
    if isinstance(values, int):
        return (c_double * values)()
    return (c_double * len(values))(*values)


def npid_parameters(
    controller: NussbaumPID, reference: Reference
) -> tuple[NpidParameters, dict[str, ctypes.Array]]:
    """Return the C parameters of a controller and its reference, and the arrays they point at.

    The caller keeps the arrays alive as long as the parameters are in use.
    """
    name = next(k for k, f in NUSSBAUM_FUNCTIONS.items() if f is controller.nussbaum)
    g = controller.gains
    fields, arrays = reference_fields(reference)
    arrays["centres"] = doubles(controller.rbf.centres.tolist())
    parameters = NpidParameters(
        joints=controller.joints, nodes=controller.rbf.nodes, nussbaum=NUSSBAUM_NUMBERS[name],
        gamma=g.gamma, k_delta=g.k_delta, alpha=g.alpha, adaptation_gain=g.adaptation_gain,
        sigma=g.sigma, centres=arrays["centres"], width=controller.rbf.width,
        zeta_dead_zone=g.zeta_dead_zone, **fields,
    )  # fmt: skip
    return parameters, arrays


def reference_fields(reference: Reference) -> tuple[dict[str, Any], dict[str, Any]]:
    """Return the ``NpidParameters`` fields of a reference and the objects they point at.

    A sinusoid: its four arrays.  A table (docs/theory.md §12): the cosines all 0
    and ``table``, the spline's knots and coefficients (``npid_table.c``).  The
    caller keeps the second dict alive as long as the fields are in use.
    """
    if not isinstance(reference, TableReference):
        arrays: dict[str, Any] = {
            "amplitude": doubles(reference.amplitude.tolist()),
            "omega": doubles(reference.angular_frequency.tolist()),
            "phase": doubles(reference.phase.tolist()),
            "offset": doubles(reference.offset.tolist()),
        }
        return dict(arrays), arrays
    knots, c = reference.coefficients()  # c: (4, pieces, n), highest power first
    arrays = {key: doubles([0.0] * reference.joints)
              for key in ("amplitude", "omega", "phase", "offset")}  # fmt: skip
    arrays["knots"] = doubles(knots.tolist())
    arrays["coefficients"] = doubles(np.ascontiguousarray(c.transpose(1, 2, 0)).ravel().tolist())
    arrays["table"] = NpidTable(len(knots) - 1, arrays["knots"], arrays["coefficients"])
    fields = {key: arrays[key] for key in ("amplitude", "omega", "phase", "offset")}
    return {**fields, "table": ctypes.pointer(arrays["table"])}, arrays


class CompiledController:
    """A sampled Nussbaum PID in C: the state lives in C arrays, one call per sample.

    The other controllers' C twins are subclasses that name their sample
    function and mirror (:attr:`sample_function`, :attr:`sampler_type`) and
    give their own fields (:meth:`law_fields`) and array lengths
    (:meth:`array_sizes`); the shared part of every sampler (``NpidSamplerIo``)
    is made here, so the loops drive them all alike.

    Parameters
    ----------
    controller : NussbaumPID
        The Python controller whose gains, network and Nussbaum function to use.
    reference : Reference
        The reference generator.
    period : float
        Sample period h (s).
    max_abs_u, max_zeta : float
        The scenario's divergence limits.
    delay : bool
        Apply the command one sample later (a one-sample computation delay).
    deployment : Deployment or None
        The deployment layer (None: the paper's law alone).
    gain_bound : float
        With `deployment`: the bound on K its guard enforces (``math.inf``: none).

    Raises
    ------
    ValueError
        For a deployment layer on a controller that has none.

    Attributes
    ----------
    terms : ctypes array
        Reference, errors, u and its parts, zeta, N, kappa_Delta, K_eff and
        ||psi_hat|| of the last sample (layout of ``NPID_T_*`` in ``nussbaum_pid.h``).
    u : ctypes array
        The command applied to the plant by the last sample.
    """

    #: The C sample function, the mirror of its sampler, whether it takes a deployment layer.
    sample_function, sampler_type, deploys = "npid_sample", NpidSampler, True

    def __init__(
        self,
        controller: Any,
        reference: Reference,
        period: float,
        max_abs_u: float,
        max_zeta: float,
        delay: bool = False,
        deployment: Deployment | None = None,
        gain_bound: float = math.inf,
    ) -> None:
        if deployment is not None and not self.deploys:
            raise ValueError(f"{type(controller).__name__} has no deployment layer")
        n = controller.joints
        self.joints = n
        self._sample = typed_function(self.sample_function, self.sampler_type, c_double)
        self._library = load_library()
        # The arrays are kept as attributes: the C structs only point at them.
        self._arrays: dict[str, Any] = {}
        self.q, self.qd = doubles(n), doubles(n)
        self.u, self.u_held = doubles(n), doubles(n)
        state, terms = self.array_sizes(controller)
        self.xi, self.dxi = doubles(controller.initial_state().tolist()), doubles(state)
        self.terms = doubles(terms)
        io = NpidSamplerIo(period, max_abs_u, max_zeta, int(delay), 1, self.q, self.qd, self.u,
                           self.u_held, self.xi, self.dxi, self.terms, self.q, 0)  # fmt: skip
        self._sampler = self.sampler_type(io, *self.law_fields(controller, reference))
        self.deployed: NpidDeploymentState | None = None
        if deployment is not None:
            self._deploy(deployment, gain_bound)
        self._pointer = byref(self._sampler)

    def array_sizes(self, controller: Any) -> tuple[int, int]:
        """Return the lengths of xi and of the terms array."""
        return controller.state_size, terms_size(controller.joints)

    def law_fields(self, controller: Any, reference: Reference) -> tuple:
        """Return the sampler's fields after ``io``, keeping what they point at alive."""
        parameters, self._arrays = npid_parameters(controller, reference)
        self._scratch = doubles(scratch_size(controller.joints, controller.rbf.nodes))
        return parameters, self._scratch

    def _deploy(self, deployment: Deployment, gain_bound: float) -> None:
        """Give the sampler the deployment layer, its parameters and its zeroed state."""
        n = self.joints
        values = deployment_parameters(deployment, gain_bound, n)
        self._arrays["u_max"] = doubles(values.pop("u_max"))
        self._arrays["rate_max"] = doubles(values.pop("rate_max"))
        self._deployment = NpidDeployment(
            u_max=self._arrays["u_max"], rate_max=self._arrays["rate_max"], **values
        )
        state = {name: doubles(n) for name in ("u_last", "e_last", "u_cmd", "at_limit")}
        state["integrated"] = (c_int * n)(*([1] * n))
        state["saturated"], state["rate_limited"] = (c_long * n)(), (c_long * n)()
        self._arrays |= state
        self.deployed = NpidDeploymentState(**state)
        self._sampler.deployment = ctypes.pointer(self._deployment)
        self._sampler.deployed = ctypes.pointer(self.deployed)
        self.gain_bound = gain_bound

    #: The controller's own results columns, which C writes after the Nussbaum PID's terms.
    own_columns: tuple[str, ...] = ()

    def deployment_sources(self) -> dict[str, int]:
        """Return the address of each of the layer's results columns, by name (none if off)."""
        s, n = self.deployed, self.joints
        if s is None:
            return {}
        at = ctypes.addressof
        values = [at(s.u_cmd.contents) + 8 * i for i in range(n)]
        values += [at(s.at_limit.contents) + 8 * i for i in range(n)]
        values += [at(s) + getattr(NpidDeploymentState, f).offset for f in ("guard", "k_applied")]
        return dict(zip(deployment_column_names(n), values, strict=True))

    def deployment_row(self) -> list[float]:
        """Return the layer's results columns of the last sample (``deployment_column_names``)."""
        return [c_double.from_address(a).value for a in self.deployment_sources().values()]

    def handover(self) -> tuple[int, int, ctypes._Pointer]:
        """Return what a C loop calls: the sample function, its sampler, the advance flag."""
        sampler = self._sampler
        at = ctypes.addressof(sampler) + type(sampler).io.offset + NpidSamplerIo.advance.offset
        advance = c_int.from_address(at)
        return (ctypes.cast(self._sample, ctypes.c_void_p).value, ctypes.addressof(sampler),
                ctypes.pointer(advance))  # fmt: skip

    def deployment_summary(self) -> dict:
        """Return the enforced bound and the fractions of samples at each bound (the summary's)."""
        s, n = self.deployed, self.joints
        counts = BoundCounts(s.steps, s.guard_steps, s.saturated[:n], s.rate_limited[:n])
        return bounds_summary(self.gain_bound, counts)

    def read_from(self, q: ctypes.Array, qd: ctypes.Array, measured: ctypes.Array) -> None:
        """Read the measurements from other buffers from now on (e.g. the plant's).

        `measured` is every measured output (q, qd and torques), all refused when
        not finite, as the Python loop refuses them.
        """
        self._measured = (q, qd, measured)  # kept alive while C points at them
        io = self._sampler.io
        io.q, io.qd = ctypes.cast(q, Doubles), ctypes.cast(qd, Doubles)
        io.measured, io.n_measured = ctypes.cast(measured, Doubles), len(measured)

    def write_to(self, u: ctypes.Array) -> None:
        """Write the applied command into another buffer from now on (e.g. the plant's)."""
        self.u = u
        self._sampler.io.u_out = ctypes.cast(u, Doubles)

    def set_advance(self, advance: bool) -> None:
        """Choose whether a sample also steps the state (off for the last sample)."""
        self._sampler.io.advance = int(advance)

    def sample(self, t: float) -> int:
        """Run one sample at time t; return ``OK`` or the code of the limit it broke."""
        return self._sample(self._pointer, t)

    def sampler(self) -> tuple[ctypes.CDLL, object]:
        """Return the C function and its first argument, for a loop that calls it itself."""
        return self._sample, self._pointer
