"""Errors of the simulator bridge; all derive from the project's RabbitError."""
from rabbit_description.errors import ParameterError, RabbitError


class ConfigError(ParameterError):
    """A simulator setting (SimConfig, PlantConfig, SensorConfig field) is invalid."""


class PlantError(RabbitError):
    """The plant cannot continue: a non-finite state or input, a singular contact problem, chatter."""


class InitialStateError(PlantError, ValueError):
    """An initial state is malformed or inconsistent with its contact set."""


class InputError(RabbitError, ValueError):
    """A value handed to the simulator (a push, an effort) is malformed."""


__all__ = ["RabbitError", "ConfigError", "PlantError", "InitialStateError", "InputError"]
