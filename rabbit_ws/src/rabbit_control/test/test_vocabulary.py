"""The cores' vocabulary equals the messages' constants (the cores never import message classes)."""
from rabbit_msgs.msg import GaitPhase, HybridState, MotorCommand

from rabbit_control import vocabulary as V


def test_legs_phases_and_modes_equal_the_rabbit_msgs_constants():
    assert (V.LEG_LEFT, V.LEG_RIGHT, V.LEG_NONE) == (HybridState.LEG_LEFT, HybridState.LEG_RIGHT, HybridState.LEG_NONE)
    msg_phases = {k[len("PHASE_"):]: getattr(GaitPhase, k) for k in dir(GaitPhase) if k.startswith("PHASE_")}
    assert msg_phases == {p.name: int(p) for p in V.Phase}
    msg_modes = {k: getattr(MotorCommand, k) for k in dir(MotorCommand) if k.startswith("MODE_")}
    assert msg_modes == {k: getattr(V, k) for k in dir(V) if k.startswith("MODE_")}


def test_every_core_uses_the_one_vocabulary():
    from rabbit_control.commutation import leg_commutation, legs
    from rabbit_control.control import hzd_controller
    assert leg_commutation.Phase is V.Phase
    assert (legs.LEG_LEFT, legs.LEG_NONE) == (V.LEG_LEFT, V.LEG_NONE)
    assert (hzd_controller.MODE_SAFE, hzd_controller.MODE_WALK) == (V.MODE_SAFE, V.MODE_WALK)
