"""exumodal: closed-loop modal analysis of Exudyn multibody systems with feedback controllers."""

from .controllers import PDController, controllers_of
from .eigen import modal_analysis, solve_modes
from .errors import (
    AccuracyWarning,
    ExumodalError,
    InputTypeError,
    ModelError,
    OutputPathError,
    ParameterError,
    RerunDisabledWarning,
    SimulationError,
)
from .linearize import CoordinateLabel, LinearizedSystem, linearize
from .rerun import log_modes
from .results import ModalResult
from .scripts import load_model
from .transient import TimeHistory, simulate

__all__ = [
    "AccuracyWarning",
    "CoordinateLabel",
    "ExumodalError",
    "InputTypeError",
    "LinearizedSystem",
    "ModalResult",
    "ModelError",
    "OutputPathError",
    "PDController",
    "ParameterError",
    "RerunDisabledWarning",
    "SimulationError",
    "TimeHistory",
    "controllers_of",
    "linearize",
    "load_model",
    "log_modes",
    "modal_analysis",
    "simulate",
    "solve_modes",
]
