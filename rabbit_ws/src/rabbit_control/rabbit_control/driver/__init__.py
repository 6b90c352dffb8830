"""The encoder driver: RawSensors counts -> measured joint states and debounced contacts."""
from rabbit_control.driver.debounce import ContactDebouncer
from rabbit_control.driver.encoder_driver import DriverOutput, EncoderDriver, EncoderDriverConfig
from rabbit_control.driver.encoders import EncoderScales, wrap_angle
from rabbit_control.driver.velocity import FixedLagSlope

__all__ = ["ContactDebouncer", "DriverOutput", "EncoderDriver", "EncoderDriverConfig", "EncoderScales",
           "FixedLagSlope", "wrap_angle"]
