"""The catalogue of built-in arms: each arm described once.

An :class:`ArmModel` holds what both the build (:mod:`fmu_ctrl.builtin.build`, via
:mod:`fmu_ctrl.builtin.codegen`) and the design (:mod:`fmu_ctrl.analysis.scenario_design`) need:
identifier, GUID, the C file of its equations, and the default link
parameters, which are the FMU's parameter start values.  :meth:`ArmModel.mass_matrix`
computes M(q) of the planar n-link arm from those parameters, so the review's
inertia range is read from the same description the FMU is built from.  The
arms, their conventions and why the TwoLinkArm's defaults are what they are:
docs/theory.md §3 and §4.

References
----------
.. [1] H. Rahimi Nohooji and H. Voos, "Nussbaum Function Based Approach for
   Tracking Control of Robot Manipulators," conference paper, University of
   Luxembourg (SnT), section IV: the two-link arm's masses, lengths and
   inertias; section II, Assumption 1: links as slender rods.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fmu_ctrl.exceptions import InputError

if TYPE_CHECKING:
    import numpy as np

#: ``modelIdentifier`` of the default built-in plant, also its shared library's name.
MODEL_IDENTIFIER = "TwoLinkArm"


@dataclass(frozen=True)
class ArmModel:
    """Description of one built-in planar arm FMU (the single source of truth).

    Parameters
    ----------
    identifier : str
        ``modelIdentifier`` and ``modelName``; also the shared library's name.
    guid : str
        The FMU's GUID, written to the XML and compiled into the binary.
    equations : tuple of str
        Model-specific C files in ``plant_fmu/src`` (sources and headers).
    masses, lengths, centres, inertias : tuple of float
        Default ``m_i`` (kg), ``l_i`` (m), ``lc_i`` (m) and ``I_i`` (kg.m2,
        about the joint axis), one per link.
    q0 : tuple of float
        Default initial joint angles (rad); ``qd0`` defaults to zero.
    description : str
        One-line description for ``modelDescription.xml``.
    """

    identifier: str
    guid: str
    equations: tuple[str, ...]
    masses: tuple[float, ...]
    lengths: tuple[float, ...]
    centres: tuple[float, ...]
    inertias: tuple[float, ...]
    q0: tuple[float, ...]
    description: str

    @property
    def n_links(self) -> int:
        """Number of links (and joints, inputs, angles)."""
        return len(self.masses)

    def link_parameters(self, overrides: Mapping[str, float] | None = None) -> dict[str, float]:
        """Return the FMI link parameters ``m<i>, l<i>, lc<i>, I<i>``: defaults, then `overrides`.

        Parameters
        ----------
        overrides : mapping, optional
            FMI parameter values (a scenario's ``plant.parameters``); others are ignored.
        """
        values = {}
        for i in range(self.n_links):
            j = i + 1
            values |= {f"m{j}": self.masses[i], f"l{j}": self.lengths[i]}
            values |= {f"lc{j}": self.centres[i], f"I{j}": self.inertias[i]}
        overrides = overrides or {}
        return {name: float(overrides.get(name, value)) for name, value in values.items()}

    def mass_matrix(
        self, q: np.ndarray, overrides: Mapping[str, float] | None = None
    ) -> np.ndarray:
        """Return M(q) of the planar arm, shape (len(q), n, n).

        Joint angles are relative (q_i of link i to link i-1); ``I<i>`` is link i's
        moment of inertia about joint i, so about its centre of mass it is
        I_i - m_i lc_i^2.  M = sum over links of m_i Jv_i^T Jv_i + (I_i - m_i lc_i^2)
        Jw_i^T Jw_i, with Jv_i the Jacobian of link i's centre of mass and Jw_i
        that of its absolute angle.  For two links this is the closed-form M(q2)
        of docs/theory.md §3.3.

        Parameters
        ----------
        q : ndarray, shape (points, n)
            Joint angles, rad (M does not depend on q_1).
        overrides : mapping, optional
            FMI parameter values replacing the defaults.

        Returns
        -------
        ndarray
        """
        # numpy here, not at the top: the command line's parser lists the catalogue's
        # arms, and `fmu-ctrl --help` (or a simulate's figure worker start) need not wait
        # for numpy.
        import numpy as np

        p = self.link_parameters(overrides)
        n = self.n_links
        q = np.atleast_2d(np.asarray(q, dtype=float))
        theta = np.cumsum(q, axis=1)  # absolute link angles
        normal = np.stack((-np.sin(theta), np.cos(theta)), axis=-1)  # d/dtheta of (cos, sin)
        mass = np.zeros((q.shape[0], n, n))
        for i in range(n):
            m, lc, inertia = p[f"m{i + 1}"], p[f"lc{i + 1}"], p[f"I{i + 1}"]
            # Column k of Jv_i: sum over links j = k..i-1 of l_j normal_j, plus lc_i normal_i.
            reach = [p[f"l{j + 1}"] * normal[:, j] for j in range(i)] + [lc * normal[:, i]]
            columns = [sum(reach[k:]) for k in range(i + 1)]
            jv = np.stack(columns, axis=-1)  # (points, 2, i + 1)
            mass[:, : i + 1, : i + 1] += m * np.einsum("pak,pal->pkl", jv, jv)
            mass[:, : i + 1, : i + 1] += inertia - m * lc**2  # Jw_i is ones over joints 1..i
        return mass


def _rods(masses: tuple[float, ...], lengths: tuple[float, ...]) -> dict[str, tuple]:
    """Uniform slender rods: centre of mass at l/2, inertia m l^2 / 3 about the joint."""
    return {
        "masses": masses,
        "lengths": lengths,
        "centres": tuple(length / 2 for length in lengths),
        "inertias": tuple(m * length**2 / 3 for m, length in zip(masses, lengths, strict=True)),
    }


_EQUATION = "M(q) qdd + C(q, qd) qd + G(q) = sat(kappa u, tau_max) - b qd - fc tanh(qd / vs)"

#: Torque limit and joint friction (plant_fmu/src/joints.h), shared by the arms' equations.
JOINT_SOURCES = ("joints.c", "joints.h")

ARMS: dict[str, ArmModel] = {
    "TwoLinkArm": ArmModel(
        identifier="TwoLinkArm",
        guid="{f9e71f36-4ac6-4073-813e-a0090be0a26e}",
        equations=("two_link_arm.c", "two_link_arm.h", *JOINT_SOURCES),
        masses=(5.0, 2.0),
        lengths=(1.0, 0.75),
        centres=(0.5, 0.375),
        inertias=(1.66, 0.37),  # the paper's values: m l^2 / 3 of a rod to two digits
        q0=(math.pi / 2, -math.pi / 2),
        description=f"Two-link planar manipulator in the vertical plane: {_EQUATION}",
    ),
    "ThreeLinkArm": ArmModel(
        identifier="ThreeLinkArm",
        guid="{f93327df-82e2-4501-b106-84f031f2b8cc}",
        equations=("nlink_arm.c", *JOINT_SOURCES),
        **_rods((5.0, 2.0, 1.0), (1.0, 0.75, 0.5)),
        q0=(math.pi / 2, -math.pi / 2, 0.0),
        description=f"Three-link planar manipulator (slender rods), vertical plane: {_EQUATION}",
    ),
}

#: Names accepted by :func:`builtin_plant_fmu` and :func:`build_plant`.
BUILTIN_MODELS: tuple[str, ...] = tuple(ARMS)


def arm_model(model: str) -> ArmModel:
    """Return the description of built-in `model`."""
    try:
        return ARMS[model]
    except KeyError:
        choices = ", ".join(ARMS)
        raise InputError(f"unknown built-in plant model {model!r} (choose {choices})") from None
