"""Errors of the control packages; all derive from the project's RabbitError."""
from rabbit_description.errors import ParameterError, RabbitError


class GaitError(RabbitError, ValueError):
    """A gait file is missing, malformed, inconsistent, or designed on another model."""


class DesignError(RabbitError):
    """Gait optimisation failed to find a feasible gait."""


class InputError(RabbitError, ValueError):
    """A message or value given to a node core is malformed (NaN, wrong length, wrong cycle)."""


class RecordingError(RabbitError):
    """An MCAP file cannot be written or read (truncated, corrupt, wrong layout)."""


__all__ = ["RabbitError", "ParameterError", "GaitError", "DesignError", "InputError", "RecordingError"]
