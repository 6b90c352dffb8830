"""Double-support gravity compensation: the torques hold the pose at rest, and they are the
smallest of all that do (no torque wasted pushing the feet apart)."""
import numpy as np
import pytest
from scipy.linalg import null_space

from rabbit_control.control import double_support_gravity_torque
from rabbit_description.dynamics import constrained_dynamics
from rabbit_description.model import B, RabbitModel

RABBIT = RabbitModel()


@pytest.mark.parametrize("width, knee, pitch", [(0.3, 0.2, 0.0), (0.4, 0.1, 0.1), (0.2, 0.5, -0.1)])
def test_the_gravity_torque_holds_a_double_support_pose_with_the_least_torque(width, knee, pitch):
    data = RABBIT.create_data()
    q = RABBIT.standing_configuration(stance_width_m=width, knee_rad=knee, pitch_rad=pitch)
    u = double_support_gravity_torque(RABBIT, data, q)
    qdd, F = constrained_dynamics(RABBIT, data, q, np.zeros(7), B @ u, [0, 1])
    np.testing.assert_allclose(qdd, 0.0, atol=1e-9)
    assert np.all(F[:, 1] > 0)
    # every other static solution differs by an internal force along the null space of the base rows
    Et = np.hstack([RABBIT.foot_jacobian(data, q, leg).T for leg in (0, 1)])
    n = null_space(Et[:3])[:, 0]
    d = Et[3:] @ n
    assert abs(u @ d) < 1e-9 * (1 + np.linalg.norm(u) * np.linalg.norm(d))   # stationary: |u + l d| is least at l = 0
    assert np.linalg.norm(u + 0.1 * d) > np.linalg.norm(u)
