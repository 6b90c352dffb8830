"""RABBIT's hybrid plant: seven-DOF dynamics with rigid or compliant ground contact.

``HybridPlant`` is the core; ``PlantConfig`` its settings; ``PlantEvent`` its events.
"""
from rabbit_sim_bridge.plant.actuators import JointFriction, Saturation, saturate
from rabbit_sim_bridge.plant.config import PlantConfig
from rabbit_sim_bridge.plant.contact import CompliantGround, ContactMode, FootMode
from rabbit_sim_bridge.plant.errors import ConfigError, InitialStateError, PlantError
from rabbit_sim_bridge.plant.events import PlantEvent
from rabbit_sim_bridge.plant.hybrid import HybridPlant

__all__ = ["HybridPlant", "PlantConfig", "PlantEvent", "ContactMode", "FootMode", "CompliantGround",
           "JointFriction", "Saturation", "saturate", "ConfigError", "InitialStateError", "PlantError"]
