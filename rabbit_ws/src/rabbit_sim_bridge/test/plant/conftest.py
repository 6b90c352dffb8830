"""Shared helpers of the plant tests."""
import numpy as np
import pytest


def _standing_torques(rabbit, q):
    """Joint torques u (4,) [N m] and normal forces F_N (2,) [N] holding ``q`` at rest on both feet with no
    tangential force: the equilibrium G(q) = B u + E_z^T F_N, rows z, pitch and the four joints (the x row
    is 0 = 0: gravity and E_z have no x component)."""
    data = rabbit.create_data()
    G = rabbit.gravity(data, q)
    Ez = np.vstack([rabbit.foot_jacobian(data, q, leg)[1] for leg in (0, 1)])  # (2, 7)
    A = np.zeros((6, 6))
    A[:, :4] = np.eye(7)[1:, 3:]          # B rows 1..6
    A[:, 4:] = Ez[:, 1:].T
    sol = np.linalg.solve(A, G[1:])
    assert abs(G[0]) < 1e-12 and np.allclose(Ez[:, 0], 0.0)
    return sol[:4], sol[4:]


@pytest.fixture(scope="session")
def standing_torques():
    return _standing_torques
