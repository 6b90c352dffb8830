"""Sensor emulation: encoders and contact switches as RABBIT's dSPACE board read them."""
from rabbit_sim_bridge.io.encoders import absolute_counts, incremental_counts
from rabbit_sim_bridge.io.sensors import RawReading, SensorConfig, SensorSuite
from rabbit_sim_bridge.io.switches import ContactSwitches

__all__ = ["RawReading", "SensorConfig", "SensorSuite", "ContactSwitches", "absolute_counts", "incremental_counts"]
