"""legpress engine: the science, as pure functions over numpy arrays.

The engine never imports the app (``app``), a database, the web framework or
the worker; ``tests/test_import_contract.py`` enforces it.
"""

from engine.errors import (
    FitError,
    LegpressError,
    LiftFailedError,
    ModelError,
    RecordingError,
    SolverError,
)
from engine.fibres import kinetic_parameters, v_max_m_s
from engine.fit import FitResult, MeasuredLift, fit_lifts
from engine.params import (
    GRAVITY_M_S2,
    THESIS_SINGLE_FIBRE,
    Athlete,
    FibreProperties,
    Lift,
    Machine,
    ModelParameters,
    nondimensionalise,
    thesis_parameters,
)
from engine.simulate import (
    BatchTrajectory,
    LiftMetrics,
    NondimensionalTrajectory,
    Trajectory,
    one_rm_at_start_angle_kg,
    simulate,
    simulate_batch,
    simulate_nondimensional,
)

__all__ = [
    "GRAVITY_M_S2",
    "THESIS_SINGLE_FIBRE",
    "Athlete",
    "BatchTrajectory",
    "FibreProperties",
    "FitError",
    "FitResult",
    "LegpressError",
    "Lift",
    "LiftFailedError",
    "LiftMetrics",
    "Machine",
    "MeasuredLift",
    "ModelError",
    "ModelParameters",
    "NondimensionalTrajectory",
    "RecordingError",
    "SolverError",
    "Trajectory",
    "fit_lifts",
    "kinetic_parameters",
    "nondimensionalise",
    "one_rm_at_start_angle_kg",
    "simulate",
    "simulate_batch",
    "simulate_nondimensional",
    "thesis_parameters",
    "v_max_m_s",
]
