"""Leg commutation: which leg is the stance leg, touchdown guards, falls and stops."""
from rabbit_control.commutation.leg_commutation import (CommutationConfig, LegCommutation, Phase, PhaseOutput,
                                                        single_phase, stance_of)
from rabbit_control.commutation.legs import LEG_LEFT, LEG_NONE, LEG_RIGHT, front_leg

__all__ = ["CommutationConfig", "LegCommutation", "Phase", "PhaseOutput", "single_phase", "stance_of",
           "LEG_LEFT", "LEG_NONE", "LEG_RIGHT", "front_leg"]
