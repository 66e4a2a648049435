"""exumodal: closed-loop modal analysis of Exudyn multibody systems with feedback controllers."""

from .controllers import Actuator, PDController, PIDController, Sensor, StateSpaceController, controllers_of
from .control import from_controller
from .eigen import modal_analysis, solve_modes
from .frequency import FrequencyResponse, ResonancePeak, frequency_response
from .sensitivity import LoopSensitivity, sensitivity, sensitivity_zone
from .errors import (
    AccuracyWarning,
    ClosedLoopWarning,
    DroppedVelocitiesWarning,
    ExecutorWarning,
    ExumodalError,
    FailedPointsWarning,
    InputTypeError,
    ModelError,
    NonEquilibriumWarning,
    OutputPathError,
    ParameterError,
    RerunDisabledWarning,
    SaturationWarning,
    SimulationError,
    SweepError,
)
from .identify import identify_modes, zero_crossing_period
from .linearize import CoordinateLabel, LinearizedSystem, OperatingPoint, find_operating_point, linearize
from .rerun import log_modes
from .results import ModalResult
from .scripts import load_model
from .boundaries import Boundary
from .sweep import SerialExecutor, SweepFailure, SweepResult, sweep
from .tracking import mac, track_modes
from .transient import TimeHistory, simulate
from .verify import verify

__all__ = [
    "AccuracyWarning",
    "Actuator",
    "Boundary",
    "ClosedLoopWarning",
    "DroppedVelocitiesWarning",
    "CoordinateLabel",
    "ExecutorWarning",
    "ExumodalError",
    "FrequencyResponse",
    "FailedPointsWarning",
    "InputTypeError",
    "LoopSensitivity",
    "LinearizedSystem",
    "ModalResult",
    "ModelError",
    "NonEquilibriumWarning",
    "OperatingPoint",
    "OutputPathError",
    "PDController",
    "PIDController",
    "ResonancePeak",
    "ParameterError",
    "RerunDisabledWarning",
    "SaturationWarning",
    "Sensor",
    "SerialExecutor",
    "SimulationError",
    "StateSpaceController",
    "SweepError",
    "SweepFailure",
    "SweepResult",
    "TimeHistory",
    "controllers_of",
    "find_operating_point",
    "frequency_response",
    "from_controller",
    "identify_modes",
    "linearize",
    "load_model",
    "log_modes",
    "mac",
    "modal_analysis",
    "simulate",
    "solve_modes",
    "sensitivity",
    "sensitivity_zone",
    "sweep",
    "track_modes",
    "verify",
    "zero_crossing_period",
]
