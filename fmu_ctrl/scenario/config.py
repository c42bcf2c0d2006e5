"""A validated scenario as frozen dataclasses: what every part of a run reads.

:class:`Scenario` and its blocks (:class:`PlantConfig`, :class:`ControllerConfig`,
:class:`SimulationConfig` with its :class:`Limits`, :class:`OutputConfig`) are
made only by :mod:`fmu_ctrl.scenario.conversion` from a document
:mod:`fmu_ctrl.scenario.checks` accepted; ``docs/scenario-format.md`` documents
every field.  :mod:`fmu_ctrl.scenario.scenario` is the entry point.
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from fmu_ctrl.controllers.deployment import Deployment
from fmu_ctrl.controllers.disturbance import TableDisturbance
from fmu_ctrl.controllers.noise import MeasurementNoise
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPIDGains
from fmu_ctrl.controllers.reference import Reference
from fmu_ctrl.fmu.archive import ArchiveLimits
from fmu_ctrl.scenario.baseline_config import BaselineConfig
from fmu_ctrl.scenario.builtin_name import builtin_model_named
from fmu_ctrl.scenario.switching_config import SwitchingConfig

#: ``output.tracking_tolerance`` unless given [rad]: the bound of ``tracks`` in summary.json.
DEFAULT_TRACKING_TOLERANCE = 0.1
MODEL_EXCHANGE, CO_SIMULATION = "model_exchange", "co_simulation"
#: How messages name a scenario given as a dict (:func:`scenario_from_dict`), and its default name.
DICT_SOURCE, DICT_NAME = "<dict>", "scenario"
#: The top-level key editors read to find a file's schema: accepted and ignored.
SCHEMA_KEY = "$schema"


@dataclass(frozen=True)
class Signal:
    """One FMU variable mapped onto a controller signal.

    Attributes
    ----------
    name : str
        FMI variable name.
    scale : float
        Unit or sign factor: FMU input = scale * u; q = scale * FMU output.
    """

    name: str
    scale: float = 1.0


@dataclass(frozen=True)
class VelocityEstimator:
    """How q_dot is obtained when the FMU gives positions only.

    Attributes
    ----------
    kind : str
        ``"backward_difference"`` (sampled mode only) or ``"filtered_derivative"``,
        the first-order filter ``omega s / (s + omega)``.
    cutoff_hz : float
        Cut-off of the filtered derivative, Hz (``omega = 2 pi cutoff_hz``).
    """

    kind: str
    cutoff_hz: float = math.inf


@dataclass(frozen=True)
class PlantConfig:
    """Which FMU is the plant and how the controller's signals map onto it.

    Attributes
    ----------
    fmu : str
        An absolute FMU path, or ``"builtin:<Model>"`` for a model built from plant_fmu/.
    parameters : Mapping[str, float]
        Start values to set, by FMI variable name (kappa already expanded).
    inputs, positions : tuple of Signal
        FMU variables receiving u and giving q; one per joint.
    velocities : tuple of Signal
        FMU variables giving q_dot; empty when a velocity estimator is used.
    torques : tuple of Signal
        FMU variables giving the applied torque, recorded if present; may be empty.
    recorded : tuple of str
        Further FMU variables recorded by name (``output.plant_variables``), unscaled.
    interface : str or None
        ``"model_exchange"``, ``"co_simulation"``, or None to choose by mode.
    velocity_estimator : VelocityEstimator or None
        Set when q_dot comes from the positions.
    measurement_noise : MeasurementNoise or None
        Noise added to the measured q (sampled mode).
    fmi_version : int
        FMI version of the built-in plant, 2 or 3 (``plant.fmi_version``); 2 for an FMU file,
        whose version its model description gives.
    compile_sources : bool
        Compile a source-only FMU at load time (``plant.compile_sources``, ``--compile-sources``).
    start_positions : tuple of Signal
        FMU parameters that set the start pose (``plant.start_positions``): parameter = q0 / scale.
    """

    fmu: str
    parameters: Mapping[str, float]
    inputs: tuple[Signal, ...]
    positions: tuple[Signal, ...]
    velocities: tuple[Signal, ...]
    torques: tuple[Signal, ...]
    interface: str | None = None
    velocity_estimator: VelocityEstimator | None = None
    measurement_noise: MeasurementNoise | None = None
    archive_limits: ArchiveLimits = field(default_factory=ArchiveLimits)
    recorded: tuple[str, ...] = ()  # output.plant_variables: read at every results row
    fmi_version: int = 2
    compile_sources: bool = False
    start_positions: tuple[Signal, ...] = ()  # plant.start_positions: for fmu-ctrl identify

    @property
    def builtin_model(self) -> str | None:
        """Model name of a built-in plant, or None for an FMU file."""
        return builtin_model_named(self.fmu)


@dataclass(frozen=True)
class ControllerConfig:
    """The controller: the Nussbaum PID's design, a baseline's or the sign-switching PID's."""

    gains: NussbaumPIDGains | None
    nussbaum: str = "zeta2_cos"
    rbf_nodes: int = 20
    rbf_span: tuple[float, float] = (-12.5, 12.5)
    rbf_width: float = 1.0
    initial_zeta: float = 0.0
    type: str = "nussbaum_pid"
    baseline: BaselineConfig | None = None
    deployment: Deployment | None = None  # controller.deployment; None = layer off
    switching: SwitchingConfig | None = None  # controller.type "sign_switching_pid"


@dataclass(frozen=True)
class Limits:
    """Bounds that end a run as diverged, and the wall-clock budget."""

    max_abs_q: float = 1.0e3
    max_abs_u: float = 1.0e5
    max_zeta: float = 1.0e3
    max_wall_time: float = 600.0
    # Resource bounds checked before the run (fmu_ctrl/sim/limits.py, fmu_ctrl/fmu/archive.py).
    max_memory_mib: float = 4096.0
    max_fmu_steps: float = 1.0e9
    max_fmu_unpacked_mib: float = 1024.0
    max_fmu_entries: float = 10000.0


@dataclass(frozen=True)
class SimulationConfig:
    """How the closed loop is integrated and sampled.

    In ``"sampled"`` mode the controller runs every `period` seconds (forward
    Euler on its states, zero-order hold on u) and the plant is advanced between
    samples: a model-exchange FMU by scipy's ``dopri5`` restarted at each sample
    (with `rtol`, `atol`), a co-simulation FMU by `substeps` calls of doStep.
    `one_sample_delay` applies the command computed at a sample one period
    later (zero before the first), as a controller whose computation takes a
    period does, and as a master that steps every FMU before it transfers
    outputs (libcosim) runs the loop.  `controller_implementation` picks the
    Python controller or its compiled twin (``"auto"``: compiled when a C
    compiler is available).
    """

    stop_time: float
    mode: str = "continuous"
    period: float | None = None
    substeps: int = 1
    solver: str = "LSODA"
    rtol: float = 1.0e-6
    atol: float = 1.0e-8
    max_step: float = math.inf
    output_interval: float = 0.01
    one_sample_delay: bool = False
    controller_implementation: str = "auto"
    limits: Limits = field(default_factory=Limits)


@dataclass(frozen=True)
class OutputConfig:
    """Where results go and which files are written."""

    directory: Path
    csv: bool = True
    summary: bool = True
    figures: bool = True
    figure_formats: tuple[str, ...] = ("png",)
    dpi: float = 110.0
    tracking_tolerance: float = DEFAULT_TRACKING_TOLERANCE  # rad, summary.json's verdict
    formats: tuple[str, ...] = ("csv",)  # output.formats: "csv" (results.csv), "mat" (results.mat)


@dataclass(frozen=True)
class Scenario:
    """One validated experiment."""

    name: str
    source: str
    content_hash: str
    plant: PlantConfig
    reference: Reference
    controller: ControllerConfig
    simulation: SimulationConfig
    output: OutputConfig
    inertia_range: tuple[float, float] | None = None  # design.inertia_range, for check-gains
    disturbance: TableDisturbance | None = None  # disturbance: tau_d at the plant input

    @property
    def joints(self) -> int:
        """Number of joints n."""
        return self.reference.joints
