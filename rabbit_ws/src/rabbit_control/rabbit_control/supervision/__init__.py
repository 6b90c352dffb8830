"""Sensor-fault supervision on the sensors' redundancy (rclpy-free, numpy-free): see faults."""
