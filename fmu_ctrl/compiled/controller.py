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
import tempfile
from ctypes import POINTER, Structure, byref, c_double, c_int, c_long
from pathlib import Path

from fmu_ctrl.builtin.build import build_platform
from fmu_ctrl.builtin.c_sources import controller_sources, read_sources
from fmu_ctrl.builtin.compile import CFLAGS, LIBS, build_once, compile_command, run_compiler
from fmu_ctrl.controllers.deployment import (
    ANTI_WINDUP,
    DISCRETIZATIONS,
    BoundCounts,
    Deployment,
    bounds_summary,
)
from fmu_ctrl.controllers.nussbaum import NUSSBAUM_FUNCTIONS
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.controllers.reference import SinusoidReference
from fmu_ctrl.exceptions import BuildError
from fmu_ctrl.files import replace_file

#: The equations (shared with the controller FMU) and the sampler glue.
EQUATION_SOURCES = ("npid_deployment.c", "npid_deployment.h", "nussbaum_pid.c", "nussbaum_pid.h")
SAMPLER_SOURCES = ("npid_sampler.c", "npid_sampler.h")
#: The continuous-time law of continuous mode (fmu_ctrl/sim/continuous_compiled.py).
LAW_SOURCES = ("npid_law.c",)
#: The sign-switching PID's equations and its sampler glue (fmu_ctrl/compiled/switching.py).
SWITCHING_EQUATION_SOURCES = ("sign_switching.c", "sign_switching.h", "switching_deployment.c",
                              "switching_deployment.h")  # fmt: skip
SWITCHING_SAMPLER_SOURCES = ("ssw_sampler.c", "ssw_sampler.h")

#: Number of each Nussbaum function in the C code (the FMU's ``nussbaum`` parameter).
NUSSBAUM_NUMBERS: dict[str, int] = {name: i + 1 for i, name in enumerate(NUSSBAUM_FUNCTIONS)}

#: Numbers of the anti-windup schemes and discretisations in C (``NPID_AW_*``, ``NPID_EULER``).
ANTI_WINDUP_NUMBERS: dict[str, int] = {"none": 1, "conditional": 2, "freeze": 3}
DISCRETIZATION_NUMBERS: dict[str, int] = {"euler": 1, "exact": 2}
assert set(ANTI_WINDUP_NUMBERS) == set(ANTI_WINDUP)
assert set(DISCRETIZATION_NUMBERS) == set(DISCRETIZATIONS)

#: Return codes of ``npid_sample``.
OK, NONFINITE_MEASUREMENT, U_EXCEEDED, ZETA_EXCEEDED = 0, 1, 2, 3

Doubles = POINTER(c_double)


class NpidParameters(Structure):
    """Mirror of ``NpidParameters`` in ``nussbaum_pid.h``."""

    _fields_ = [
        ("joints", c_int),
        ("nodes", c_int),
        ("nussbaum", c_int),
        ("gamma", c_double),
        ("k_delta", c_double),
        ("alpha", c_double),
        ("adaptation_gain", c_double),
        ("sigma", c_double),
        ("centres", Doubles),
        ("width", c_double),
        ("amplitude", Doubles),
        ("omega", Doubles),
        ("phase", Doubles),
        ("offset", Doubles),
        ("zeta_dead_zone", c_double),
    ]


class NpidDeployment(Structure):
    """Mirror of ``NpidDeployment`` in ``npid_deployment.h`` (0 = a bound not given)."""

    _fields_ = [
        ("gain_bound", c_double),
        ("u_max", Doubles),
        ("rate_max", Doubles),
        ("anti_windup", c_int),
        ("discretization", c_int),
        ("zeta_leak", c_double),
        ("zeta_rate_max", c_double),
        ("zeta_torque_scale", c_double),
        ("zeta_dead_zone", c_double),
        ("freeze_release", c_double),
        ("soft_start", c_double),
    ]


class NpidDeploymentState(Structure):
    """Mirror of ``NpidDeploymentState`` in ``npid_deployment.h``."""

    _fields_ = [
        ("u_last", Doubles),
        ("e_last", Doubles),
        ("has_e_last", c_int),
        ("integrated", POINTER(c_int)),
        ("guard_engaged", c_int),
        ("psi_sq_at_guard", c_double),
        ("u_cmd", Doubles),
        ("at_limit", Doubles),
        ("guard", c_double),
        ("k_applied", c_double),
        ("steps", c_long),
        ("guard_steps", c_long),
        ("saturated", POINTER(c_long)),
        ("rate_limited", POINTER(c_long)),
    ]


def deployment_parameters(deployment: Deployment, gain_bound: float, joints: int) -> dict:
    """Return the C layer's parameters of `deployment` (0 for a bound not given).

    Parameters
    ----------
    deployment : Deployment
    gain_bound : float
        The enforced bound on K (``math.inf`` for none), as
        :func:`fmu_ctrl.controllers.deployment.enforced_gain_bound` returns it.
    joints : int

    Returns
    -------
    dict
        Field name of ``NpidDeployment`` -> value (per-joint limits as lists).
    """
    d = deployment

    def given(value: float | None) -> float:
        return 0.0 if value is None else float(value)

    return {
        "gain_bound": float(gain_bound),
        "u_max": list(d.u_max) if d.u_max is not None else [0.0] * joints,
        "rate_max": list(d.rate_max) if d.rate_max is not None else [0.0] * joints,
        "anti_windup": ANTI_WINDUP_NUMBERS[d.anti_windup],
        "discretization": DISCRETIZATION_NUMBERS[d.discretization],
        "zeta_leak": float(d.zeta_leak),
        "zeta_rate_max": given(d.zeta_rate_max),
        "zeta_torque_scale": given(d.zeta_torque_scale),
        "zeta_dead_zone": float(d.zeta_dead_zone),
        "freeze_release": given(d.freeze_release),
        "soft_start": float(d.soft_start),
    }


class NpidSampler(Structure):
    """Mirror of ``NpidSampler`` in ``npid_sampler.h``."""

    _fields_ = [
        ("p", NpidParameters),
        ("period", c_double),
        ("max_abs_u", c_double),
        ("max_zeta", c_double),
        ("delay", c_int),
        ("advance", c_int),
        ("q", Doubles),
        ("qd", Doubles),
        ("u_out", Doubles),
        ("u_held", Doubles),
        ("xi", Doubles),
        ("dxi", Doubles),
        ("terms", Doubles),
        ("scratch", Doubles),
        ("measured", Doubles),
        ("n_measured", c_int),
        ("deployment", POINTER(NpidDeployment)),
        ("deployed", POINTER(NpidDeploymentState)),
    ]


def source_files() -> list[Path]:
    """Return the C files the shared library is built from, sorted by name."""
    src = controller_sources().src
    names = (*EQUATION_SOURCES, *SAMPLER_SOURCES, *LAW_SOURCES, *SWITCHING_EQUATION_SOURCES,
             *SWITCHING_SAMPLER_SOURCES)  # fmt: skip
    return sorted(src / name for name in names)


def _source_hash() -> str:
    """SHA-256 over the flags and every source (name and bytes, length-prefixed)."""
    digest = hashlib.sha256(" ".join(CFLAGS + LIBS).encode())
    for path, data in read_sources(source_files()).items():
        for chunk in (path.name.encode(), data):
            digest.update(len(chunk).to_bytes(8, "little"))
            digest.update(chunk)
    return digest.hexdigest()


def library_path() -> Path:
    """Return the path of the compiled controller library, building it if needed.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    BuildError
        If there is no C compiler or compilation fails.
    """
    _, suffix = build_platform()
    target = controller_sources().build / f"libnussbaum_pid-{_source_hash()[:12]}{suffix}"
    return build_once(target, _compile_library)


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
    """Return the loaded controller library (loaded once per process)."""
    path = library_path()
    if path not in _LIBRARIES:
        library = ctypes.CDLL(str(path))
        library.npid_sample.argtypes = [POINTER(NpidSampler), c_double]
        library.npid_sample.restype = c_int
        _LIBRARIES[path] = library
    return _LIBRARIES[path]


def doubles(values: list[float] | int) -> ctypes.Array:
    """Return a new ctypes double array holding `values` (or that many zeros)."""
    if isinstance(values, int):
        return (c_double * values)()
    return (c_double * len(values))(*values)


def npid_parameters(
    controller: NussbaumPID, reference: SinusoidReference
) -> tuple[NpidParameters, dict[str, ctypes.Array]]:
    """Return the C parameters of a controller and its reference, and the arrays they point at.

    The caller keeps the arrays alive as long as the parameters are in use.
    """
    name = next(k for k, f in NUSSBAUM_FUNCTIONS.items() if f is controller.nussbaum)
    g = controller.gains
    arrays = {
        "centres": doubles(controller.rbf.centres.tolist()),
        "amplitude": doubles(reference.amplitude.tolist()),
        "omega": doubles(reference.angular_frequency.tolist()),
        "phase": doubles(reference.phase.tolist()),
        "offset": doubles(reference.offset.tolist()),
    }
    parameters = NpidParameters(
        controller.joints, controller.rbf.nodes, NUSSBAUM_NUMBERS[name], g.gamma, g.k_delta,
        g.alpha, g.adaptation_gain, g.sigma, arrays["centres"], controller.rbf.width,
        arrays["amplitude"], arrays["omega"], arrays["phase"], arrays["offset"],
        g.zeta_dead_zone,
    )  # fmt: skip
    return parameters, arrays


class CompiledController:
    """A sampled Nussbaum PID in C: the state lives in C arrays, one call per sample.

    Parameters
    ----------
    controller : NussbaumPID
        The Python controller whose gains, network and Nussbaum function to use.
    reference : SinusoidReference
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

    Attributes
    ----------
    terms : ctypes array
        Reference, errors, u and its parts, zeta, N, kappa_Delta, K_eff and
        ||psi_hat|| of the last sample (layout of ``NPID_T_*`` in ``nussbaum_pid.h``).
    u : ctypes array
        The command applied to the plant by the last sample.
    """

    def __init__(
        self,
        controller: NussbaumPID,
        reference: SinusoidReference,
        period: float,
        max_abs_u: float,
        max_zeta: float,
        delay: bool = False,
        deployment: Deployment | None = None,
        gain_bound: float = math.inf,
    ) -> None:
        n, nodes = controller.joints, controller.rbf.nodes
        self.joints = n
        self._library = load_library()
        # The arrays are kept as attributes: the C struct only points at them.
        parameters, self._arrays = npid_parameters(controller, reference)
        self.q, self.qd = doubles(n), doubles(n)
        self.u, self.u_held = doubles(n), doubles(n)
        self.xi = doubles(controller.initial_state().tolist())
        self.dxi, self.terms = doubles(len(self.xi)), doubles(9 * n + 5)
        self._scratch = doubles(4 * n + nodes)
        self._sampler = NpidSampler(
            parameters, period, max_abs_u, max_zeta, int(delay), 1,
            self.q, self.qd, self.u, self.u_held, self.xi, self.dxi, self.terms, self._scratch,
            self.q, 0,
        )  # fmt: skip
        self.deployed: NpidDeploymentState | None = None
        if deployment is not None:
            self._deploy(deployment, gain_bound)
        self._pointer = byref(self._sampler)
        self._sample = self._library.npid_sample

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

    def deployment_row(self) -> list[float]:
        """Return the layer's results columns of the last sample (``deployment_column_names``)."""
        s, n = self.deployed, self.joints
        return [*s.u_cmd[:n], *s.at_limit[:n], s.guard, s.k_applied]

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
        self._sampler.q = ctypes.cast(q, Doubles)
        self._sampler.qd = ctypes.cast(qd, Doubles)
        self._sampler.measured = ctypes.cast(measured, Doubles)
        self._sampler.n_measured = len(measured)

    def write_to(self, u: ctypes.Array) -> None:
        """Write the applied command into another buffer from now on (e.g. the plant's)."""
        self.u = u
        self._sampler.u_out = ctypes.cast(u, Doubles)

    def set_advance(self, advance: bool) -> None:
        """Choose whether a sample also steps the state (off for the last sample)."""
        self._sampler.advance = int(advance)

    def sample(self, t: float) -> int:
        """Run one sample at time t; return ``OK`` or the code of the limit it broke."""
        return self._sample(self._pointer, t)

    def sampler(self) -> tuple[ctypes.CDLL, object]:
        """Return the C function and its first argument, for a loop that calls it itself."""
        return self._sample, self._pointer
