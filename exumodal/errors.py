"""The exceptions and warnings exumodal raises.

Every exception derives from :class:`ExumodalError` and from the built-in
exception a caller would catch anyway (``ValueError``, ``TypeError``, ...), so
``except ValueError`` keeps working while ``except ExumodalError`` catches
exactly what exumodal raised.
"""


class ExumodalError(Exception):
    """Base class of all exumodal exceptions."""


class ModelError(ExumodalError, ValueError):
    """The Exudyn system or a model item is not usable as given."""


class ParameterError(ExumodalError, ValueError):
    """An argument has an impossible value (non-finite gain, negative mass, ...)."""


class InputTypeError(ExumodalError, TypeError):
    """An argument has the wrong type (a string for a gain, a float for a marker, ...)."""


class SimulationError(ExumodalError, RuntimeError):
    """A transient run failed; ``time`` is the simulation time it failed at."""

    def __init__(self, message, time):
        super().__init__(message)
        self.time = time


class SweepError(ExumodalError, RuntimeError):
    """Every point of a sweep failed (the first failure is named; a sweep with some points left returns them and warns)."""


class OutputPathError(ExumodalError, OSError):
    """An output file cannot be written where it was asked for."""


class AccuracyWarning(UserWarning):
    """A result was computed but is less accurate than exumodal promises."""


class NonEquilibriumWarning(UserWarning):
    """A linearization about a state that is not an equilibrium: its frozen modes depend on the coordinates."""


class DroppedVelocitiesWarning(UserWarning):
    """An operating point at rest was asked for a model whose state moves: its velocities are left out."""


class ClosedLoopWarning(UserWarning):
    """Part of a controller's feedback is not in the linearization (a load user function Exudyn cannot see into)."""


class SaturationWarning(UserWarning):
    """A controller's force reached its saturation in a transient: the run is nonlinear, the linearization is not."""


class RerunDisabledWarning(UserWarning):
    """A Rerun file was asked for while ``RERUN=off`` disables writing it."""


class FailedPointsWarning(UserWarning):
    """Some points of a sweep failed: ``SweepResult.failures`` has each, the others are kept."""


class ExecutorWarning(UserWarning):
    """A sweep's default executor runs its points in another way than a forkserver pool, and says why."""


def one_line(message):
    """The first paragraph of an error or warning message on one line, `` [...]`` if more follows.

    Exudyn writes a trace of Python frames after a blank line; the whole
    message stays in the exception (and its ``__cause__``).
    """
    first, *more = str(message).strip().split("\n\n", 1)
    return " ".join(first.split()) + (" [...]" if more else "")
