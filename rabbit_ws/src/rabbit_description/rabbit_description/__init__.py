"""RABBIT's description: parameters with sources, the URDF, and the Pinocchio model."""
from rabbit_description.errors import ModelError, ParameterError, RabbitError
from rabbit_description.parameters import RabbitParameters, load_parameters

__all__ = ["RabbitError", "ParameterError", "ModelError", "RabbitParameters", "load_parameters"]
