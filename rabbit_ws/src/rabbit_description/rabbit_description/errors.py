"""The project's error hierarchy.

Every error the project raises to a user derives from :class:`RabbitError`, and its
message says what was wrong, where (file, field, topic, cycle) and what to do.
"""


class RabbitError(Exception):
    """Root of every error raised by the RABBIT packages."""


class ParameterError(RabbitError, ValueError):
    """A parameter file or a parameter value is missing, malformed or out of range."""


class ModelError(RabbitError):
    """The robot description (URDF) cannot be loaded or does not match the parameters."""
