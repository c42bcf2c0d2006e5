"""Every C struct Python shares with the compiled controller, mirrored in ctypes, and its check.

The one place the C layouts are written down on the Python side: the structs of
``controller_fmu/src`` (``nussbaum_pid.h``, ``npid_table.h``, ``npid_deployment.h``,
``npid_sampler.h``, ``sign_switching.h``, ``ssw_sampler.h``, ``npid_law.h``,
``held_dopri5.h``, ``npid_loop.h``, ``kps_sampler.h``, ``ct_sampler.h``) and the numbers C and
Python both use.  Each mirror is made from one line of declarations in C order
(:data:`DECLARATIONS`, read by :func:`mirror`), so a struct is written once here.
:func:`check_mirrors` has the C compiler compare every field's offset, every
struct's size, the terms array's positions and those numbers with the headers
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
#: What ends a call of ``npid_loop_run`` (``NPID_LOOP_*``, numbered from 0 in this order).
LOOP_EVENTS = ("CHUNK_DONE", "FINISHED", "ROW_LIMIT", "COMMAND", "NONFINITE", "GET_FAILED",
               "SET_FAILED", "STEP_FAILED", "STOPPED", "MODEL_FAILED", "INTEGRATION_FAILED",
               "MODEL_ASKED")  # fmt: skip
#: The model-exchange calls a ``NPID_LOOP_MODEL_FAILED`` names: ``NPID_CALL_<key>``, numbered
#: from 1 in this order, and the fmi2 function each is.
LOOP_CALLS: dict[str, str] = {
    "SET_TIME": "fmi2SetTime", "SET_STATES": "fmi2SetContinuousStates",
    "DERIVATIVES": "fmi2GetDerivatives", "GET_REAL": "fmi2GetReal",
    "COMPLETED": "fmi2CompletedIntegratorStep",
}  # fmt: skip
#: Each of those numbers by the name of its C constant (checked against C: ``constant_checks``).
C_CONSTANTS: dict[str, int] = {
    **{NUSSBAUM_REGISTRY[name].c_name: i for name, i in NUSSBAUM_NUMBERS.items()},
    **{f"NPID_AW_{name.upper()}": i for name, i in ANTI_WINDUP_NUMBERS.items()},
    **{f"NPID_{name.upper()}": i for name, i in DISCRETIZATION_NUMBERS.items()},
    **{f"NPID_LOOP_{name}": i for i, name in enumerate(LOOP_EVENTS)},
    **{f"NPID_CALL_{name}": i + 1 for i, name in enumerate(LOOP_CALLS)},
}
#: ``NpidBeat`` of ``npid_loop.h``: told of fmi2DoStep calls made in C, nonzero stops the loop.
BEAT = ctypes.CFUNCTYPE(c_int, c_long)


#: The field types a declaration names (a mirror's name, or its name and ``*``, too).
FIELD_TYPES: dict[str, object] = {
    "int": c_int, "long": c_long, "double": c_double, "size_t": c_size_t, "void*": c_void_p,
    "double*": Doubles, "int*": POINTER(c_int), "long*": POINTER(c_long),
    "uint*": POINTER(c_uint), "void**": POINTER(c_void_p), "NpidBeat": BEAT,
}  # fmt: skip

#: Each struct's fields in C order, as ``type name, name; type name`` (``double*`` for
#: ``const double *``, ``void*`` for a function pointer C calls); the order of the entries is
#: the order the mirrors are made in (a struct after the structs it holds).
DECLARATIONS: dict[str, str] = {
    "NpidTable": "int pieces; double* knots, coefficients",
    "NpidParameters": "int joints, nodes, nussbaum; double gamma, k_delta, alpha, "
    "adaptation_gain, sigma; double* centres; double width; double* amplitude, omega, phase, "
    "offset; double zeta_dead_zone; NpidTable* table",
    "NpidDeployment": "double gain_bound; double* u_max, rate_max; int anti_windup, "
    "discretization; double zeta_leak, zeta_rate_max, zeta_torque_scale, zeta_dead_zone, "
    "freeze_release, soft_start",
    "NpidDeploymentState": "double* u_last, e_last; int has_e_last; int* integrated; "
    "int guard_engaged; double psi_sq_at_guard; double* u_cmd, at_limit; double guard, "
    "k_applied; long steps, guard_steps; long* saturated, rate_limited",
    "NpidSamplerIo": "double period, max_abs_u, max_zeta; int delay, advance; double* q, qd, "
    "u_out, u_held, xi, dxi, terms, measured; int n_measured",
    "NpidSampler": "NpidSamplerIo io; NpidParameters p; double* scratch; "
    "NpidDeployment* deployment; NpidDeploymentState* deployed",
    "SswParameters": "int joints; double gamma, gain, ratio, time_constant, threshold, "
    "threshold_growth",
    "SswSampler": "NpidSamplerIo io; SswParameters p; NpidParameters reference; int started; "
    "NpidDeployment* deployment; NpidDeploymentState* deployed",
    "KpsSampler": "NpidSamplerIo io; double gamma, gain; double* directions; "
    "NpidParameters reference",
    "CtSampler": "NpidSamplerIo io; int joints; double* masses, lengths, centres, inertias, "
    "friction; double gravity; double* kappa_inverse; double kp, kd; double* omega_sq, offset; "
    "NpidParameters reference; double* scratch",
    "NpidLaw": "NpidParameters p; double* q, qd, measured; int n_measured; double* u_out, "
    "terms, scratch",
    "HeldDopri5": "int n; double rtol, atol, first_step; long max_steps; double* work; "
    "long evaluations",
    "NpidLoop": "void* component, get_real, set_real, do_step; uint* vr_y; size_t n_y; "
    "double* y; uint* vr_u; size_t n_u; double* u; int torques; void* sample, sampler; "
    "int* advance; int joints, estimator; double decay; double* q_previous, qd_estimate; "
    "double period, step; int substeps; long total, record_every; double t; int n_columns; "
    "void** columns; double* rows; long capacity, count; int q_column, u_column, zeta_column; "
    "double max_abs_q, max_abs_u, max_zeta; long k; int code, status; double t_failed; "
    "NpidBeat beat; long beat_every, since_beat; int disturbance_rows; "
    "double* disturbance_times, disturbance_values, u_plant; double t_input; "
    "void* set_time, set_states, get_derivatives, completed_step; HeldDopri5* integrator; "
    "double* x; int failed_call, pending",
}


def fields_of(declarations: str) -> list[tuple[str, object]]:
    """Return the ctypes ``_fields_`` of one line of :data:`DECLARATIONS`."""
    fields = []
    for declaration in declarations.split(";"):
        kind, names = declaration.split(maxsplit=1)
        field_type = FIELD_TYPES[kind]
        fields += [(name.strip(), field_type) for name in names.split(",")]
    return fields


def mirror(name: str) -> type[Structure]:
    """Return the mirror of C struct `name`, and let later declarations name it (and a pointer)."""
    structure = type(name, (Structure,), {"_fields_": fields_of(DECLARATIONS[name]),
                                          "__doc__": f"Mirror of C ``{name}``."})  # fmt: skip
    FIELD_TYPES[name], FIELD_TYPES[f"{name}*"] = structure, POINTER(structure)
    return structure


(NpidTable, NpidParameters, NpidDeployment, NpidDeploymentState, NpidSamplerIo, NpidSampler,
 SswParameters, SswSampler, KpsSampler, CtSampler, NpidLaw, HeldDopri5,
 NpidLoop) = map(mirror, DECLARATIONS)  # fmt: skip
# Each name is bound to the mirror of that name (the order above is DECLARATIONS').
assert all(globals()[name] is FIELD_TYPES[name] for name in DECLARATIONS)

#: Every mirror with its C name, and the headers that declare them all.
MIRRORS: tuple[Mirror, ...] = tuple((FIELD_TYPES[name], name) for name in DECLARATIONS)
HEADERS = ("npid_sampler.h", "ssw_sampler.h", "npid_law.h", "held_dopri5.h", "npid_loop.h",
           "kps_sampler.h", "ct_sampler.h")  # fmt: skip


def check_mirrors(include: Path, cache: Path) -> None:
    """Have the C compiler check every mirror, the terms layout and the shared numbers (cached).

    Raises
    ------
    BuildError
        Naming the first field, size, position or number that differs.
    """
    extra = [*terms_checks(), *constant_checks(C_CONSTANTS)]
    check_layout(MIRRORS, HEADERS, include, cache, extra)
