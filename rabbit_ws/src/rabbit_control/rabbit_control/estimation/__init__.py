"""State estimation: measured angles and rates + stance leg -> RABBIT's full hybrid state."""
from rabbit_control.estimation.estimator import Estimator, EstimatorConfig, StateEstimate

__all__ = ["Estimator", "EstimatorConfig", "StateEstimate"]
