"""Every C struct Python shares with the compiled controller, mirrored in ctypes, and its check.

The one place the C layouts are written down on the Python side: the structs of
``controller_fmu/src`` (``nussbaum_pid.h``, ``npid_table.h``, ``npid_deployment.h``,
``npid_sampler.h``, ``sign_switching.h``, ``ssw_sampler.h``, ``npid_law.h``,
``npid_loop.h``, ``kps_sampler.h``) and the numbers C and Python both use.  :func:`check_mirrors`
has the C compiler compare every field's offset, every struct's size, the terms
array's positions and those numbers with the headers
(:mod:`fmu_ctrl.compiled.layout`); :func:`fmu_ctrl.compiled.controller.library_path`
runs it whenever it hands out the library, so nothing is used unchecked (the
result is cached: the compiler runs once per change of either side).
"""

import ctypes
from ctypes import POINTER, Structure, c_double, c_int, c_long, c_size_t, c_uint, c_void_p
from pathlib import Path

from fmu_ctrl.compiled.layout import Doubles, Mirror, check_layout, constant_checks, terms_checks
from fmu_ctrl.controllers.deployment import ANTI_WINDUP, DISCRETIZATIONS
from fmu_ctrl.controllers.nussbaum import NUSSBAUM_REGISTRY

#: Number of each Nussbaum function in the C code (the FMU's ``nussbaum`` parameter): its
#: place in the registry.
NUSSBAUM_NUMBERS: dict[str, int] = {name: i + 1 for i, name in enumerate(NUSSBAUM_REGISTRY)}

#: Numbers of the anti-windup schemes and discretisations in C (``NPID_AW_*``, ``NPID_EULER``).
ANTI_WINDUP_NUMBERS: dict[str, int] = {"none": 1, "conditional": 2, "freeze": 3}
DISCRETIZATION_NUMBERS: dict[str, int] = {"euler": 1, "exact": 2}
assert set(ANTI_WINDUP_NUMBERS) == set(ANTI_WINDUP)
assert set(DISCRETIZATION_NUMBERS) == set(DISCRETIZATIONS)
#: Each of those numbers by the name of its C constant (checked against C: ``constant_checks``).
C_CONSTANTS: dict[str, int] = {
    **{NUSSBAUM_REGISTRY[name].c_name: i for name, i in NUSSBAUM_NUMBERS.items()},
    **{f"NPID_AW_{name.upper()}": i for name, i in ANTI_WINDUP_NUMBERS.items()},
    **{f"NPID_{name.upper()}": i for name, i in DISCRETIZATION_NUMBERS.items()},
}
#: ``NpidBeat`` of ``npid_loop.h``: told of fmi2DoStep calls made in C, nonzero stops the loop.
BEAT = ctypes.CFUNCTYPE(c_int, c_long)


class NpidTable(Structure):
    """Mirror of ``NpidTable`` in ``npid_table.h``: a table reference's spline."""

    _fields_ = [("pieces", c_int), ("knots", Doubles), ("coefficients", Doubles)]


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
        ("table", POINTER(NpidTable)),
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


class SswParameters(Structure):
    """Mirror of ``SswParameters`` in ``sign_switching.h``."""

    _fields_ = [
        ("joints", c_int),
        ("gamma", c_double),
        ("gain", c_double),
        ("ratio", c_double),
        ("time_constant", c_double),
        ("threshold", c_double),
        ("threshold_growth", c_double),
    ]


class SswSampler(Structure):
    """Mirror of ``SswSampler`` in ``ssw_sampler.h``."""

    _fields_ = [
        ("p", SswParameters),
        ("reference", NpidParameters),
        ("period", c_double),
        ("max_abs_u", c_double),
        ("delay", c_int),
        ("advance", c_int),
        ("started", c_int),
        ("q", Doubles),
        ("qd", Doubles),
        ("u_out", Doubles),
        ("u_held", Doubles),
        ("xi", Doubles),
        ("dxi", Doubles),
        ("terms", Doubles),
        ("measured", Doubles),
        ("n_measured", c_int),
        ("deployment", POINTER(NpidDeployment)),
        ("deployed", POINTER(NpidDeploymentState)),
    ]


class NpidLaw(Structure):
    """Mirror of ``NpidLaw`` in ``npid_law.h`` (checked against it before the law is used)."""

    _fields_ = [
        ("p", NpidParameters),
        ("q", Doubles),
        ("qd", Doubles),
        ("measured", Doubles),
        ("n_measured", c_int),
        ("u_out", Doubles),
        ("terms", Doubles),
        ("scratch", Doubles),
    ]


class NpidLoop(Structure):
    """Mirror of ``NpidLoop`` in ``npid_loop.h``."""

    _fields_ = [
        ("component", c_void_p),
        ("get_real", c_void_p),
        ("set_real", c_void_p),
        ("do_step", c_void_p),
        ("vr_y", POINTER(c_uint)),
        ("n_y", c_size_t),
        ("y", Doubles),
        ("vr_u", POINTER(c_uint)),
        ("n_u", c_size_t),
        ("u", Doubles),
        ("torques", c_int),
        ("sample", c_void_p),
        ("sampler", c_void_p),
        ("advance", POINTER(c_int)),
        ("joints", c_int),
        ("estimator", c_int),
        ("decay", c_double),
        ("q_previous", Doubles),
        ("qd_estimate", Doubles),
        ("period", c_double),
        ("step", c_double),
        ("substeps", c_int),
        ("total", c_long),
        ("record_every", c_long),
        ("t", c_double),
        ("n_columns", c_int),
        ("columns", POINTER(c_void_p)),
        ("rows", Doubles),
        ("capacity", c_long),
        ("count", c_long),
        ("q_column", c_int),
        ("u_column", c_int),
        ("zeta_column", c_int),
        ("max_abs_q", c_double),
        ("max_abs_u", c_double),
        ("max_zeta", c_double),
        ("k", c_long),
        ("code", c_int),
        ("status", c_int),
        ("t_failed", c_double),
        ("beat", BEAT),
        ("beat_every", c_long),
        ("since_beat", c_long),
        ("disturbance_rows", c_int),
        ("disturbance_times", Doubles),
        ("disturbance_values", Doubles),
        ("u_plant", Doubles),
        ("t_input", c_double),
    ]


class KpsSampler(Structure):
    """Mirror of ``KpsSampler`` in ``kps_sampler.h``."""

    _fields_ = [
        ("gamma", c_double),
        ("gain", c_double),
        ("directions", Doubles),
        ("reference", NpidParameters),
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
        ("measured", Doubles),
        ("n_measured", c_int),
    ]


#: Every mirror with its C name, and the headers that declare them all.
MIRRORS: tuple[Mirror, ...] = tuple(
    (mirror, mirror.__name__)
    for mirror in (NpidTable, NpidParameters, NpidDeployment, NpidDeploymentState, NpidSampler,
                   SswParameters, SswSampler, NpidLaw, NpidLoop, KpsSampler)
)  # fmt: skip
HEADERS = ("npid_sampler.h", "ssw_sampler.h", "npid_law.h", "npid_loop.h", "kps_sampler.h")


def check_mirrors(include: Path, cache: Path) -> None:
    """Have the C compiler check every mirror, the terms layout and the shared numbers (cached).

    Raises
    ------
    BuildError
        Naming the first field, size, position or number that differs.
    """
    extra = [*terms_checks(), *constant_checks(C_CONSTANTS)]
    check_layout(MIRRORS, HEADERS, include, cache, extra)
