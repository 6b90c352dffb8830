"""RABBIT's simulator bridge core: the hybrid plant, its sensors and actuators (no rclpy).

``Simulator`` is what the bridge node wraps; ``rabbit_sim_bridge.plant`` is the hybrid
dynamics, ``rabbit_sim_bridge.io`` the encoders and contact switches.
"""
from rabbit_sim_bridge.io.sensors import RawReading, SensorConfig
from rabbit_sim_bridge.plant.config import PlantConfig
from rabbit_sim_bridge.plant.errors import ConfigError, InitialStateError, InputError, PlantError
from rabbit_sim_bridge.plant.events import PlantEvent
from rabbit_sim_bridge.simulator import (CommandCheck, Counters, InitialState, SimConfig, Simulator, StepReport,
                                         Truth)

__all__ = ["Simulator", "SimConfig", "PlantConfig", "SensorConfig", "InitialState", "RawReading", "CommandCheck",
           "StepReport", "Truth", "Counters", "PlantEvent", "ConfigError", "PlantError", "InitialStateError",
           "InputError"]
