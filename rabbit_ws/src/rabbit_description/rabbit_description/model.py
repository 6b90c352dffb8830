"""The Pinocchio model of RABBIT, built once, and the kinematics every package needs.

``RabbitModel`` wraps an unchanging ``pinocchio.Model`` (STYLE: one model, explicit
state). Each user -- plant, estimator, controller, gait designer -- calls
``create_data()`` for its own scratch ``Data`` and passes it to the methods, which
are pure functions of (data, q, v). Every vector ``q``/``v`` is the seven-coordinate
state of :mod:`rabbit_description.urdf` (m, rad; m/s, rad/s).

Conventions: leg index 0 = left, 1 = right. The virtual-support-leg angle of leg i is
    theta = atan2(x_hip - x_foot_i, z_hip - z_foot_i)   [rad]
the angle of the line foot -> hip from the vertical, positive when the hip is ahead of
the foot, so it increases through a forward step. The angular momentum about a point
P is the y component of sum (r - P) x m v + I omega, positive with theta-dot.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import numpy as np
import pinocchio as pin

from rabbit_description.errors import ModelError
from rabbit_description.linalg import symmetric_from_upper
from rabbit_description.parameters import RabbitParameters, load_parameters
from rabbit_description.urdf import ACTUATED_JOINTS, JOINT_NAMES, LEGS, generate_urdf

NQ = 7
NV = 7
# Indices into q and v.
IX, IZ, IPITCH = 0, 1, 2
HIP = (3, 5)    # left, right
KNEE = (4, 6)
ACTUATED = (3, 4, 5, 6)
LEFT, RIGHT = 0, 1
# Selection of the actuated coordinates: tau_full = B @ u, u in ACTUATED_JOINTS order.
B = np.zeros((NV, 4))
B[ACTUATED, range(4)] = 1.0


def installed_urdf_path() -> Path:
    try:
        from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
        try:
            p = Path(get_package_share_directory("rabbit_description")) / "urdf" / "rabbit.urdf"
            if p.is_file():
                return p
        except (PackageNotFoundError, OSError):  # not installed, or no AMENT_PREFIX_PATH
            pass
    except ImportError:  # pragma: no cover
        pass
    return Path(__file__).resolve().parent.parent / "urdf" / "rabbit.urdf"


def _build_from_xml(xml: str, where: str) -> pin.Model:
    try:
        model = pin.buildModelFromXML(xml)
    except Exception as exc:  # Pinocchio raises ValueError / RuntimeError with its parser's text
        raise ModelError(f"{where}: cannot build a Pinocchio model: {exc}") from None
    names = tuple(model.names[1:])
    if names != JOINT_NAMES:
        raise ModelError(f"{where}: joints are {names}, expected {JOINT_NAMES} in this order")
    if model.nq != NQ or model.nv != NV:
        raise ModelError(f"{where}: nq={model.nq}, nv={model.nv}; expected 7 and 7 (revolute, not continuous, joints)")
    for frame in ("hip", "torso_tip", "left_foot", "right_foot"):
        if not model.existFrame(frame):
            raise ModelError(f"{where}: frame '{frame}' is missing")
    return model


class RabbitModel:
    """RABBIT's seven-DOF rigid-body model and its kinematic quantities."""

    def __init__(self, params: Optional[RabbitParameters] = None, *, urdf_path: str | Path | None = None,
                 with_armature: bool = True) -> None:
        """Build from parameters (default: the parameter file) or from a URDF file.

        With ``urdf_path`` the URDF is read as given (the installed one, say); the
        parameters still supply what a URDF cannot carry (rotor inertia, gravity).
        """
        self.params = params if params is not None else load_parameters()
        if urdf_path is not None:
            path = Path(urdf_path)
            try:
                xml = path.read_text()
            except OSError as exc:
                raise ModelError(f"{path}: cannot read the URDF ({exc.strerror})") from None
            self.model = _build_from_xml(xml, str(path))
        else:
            self.model = _build_from_xml(generate_urdf(self.params), "<generated URDF>")
        self.model.gravity.linear = np.array([0.0, 0.0, -self.params.gravity_mps2])
        if with_armature:
            arm = np.zeros(NV)
            arm[list(ACTUATED)] = self.params.reflected_rotor_inertia_kgm2
            self.model.armature = arm
        self.foot_frame = tuple(self.model.getFrameId(f"{leg}_foot") for leg in LEGS)
        self.hip_frame = self.model.getFrameId("hip")
        self.torso_tip_frame = self.model.getFrameId("torso_tip")
        self.total_mass_kg = float(sum(inertia.mass for inertia in self.model.inertias))
        self.joint_names = JOINT_NAMES
        self.actuated_joint_names = ACTUATED_JOINTS

    def create_data(self) -> pin.Data:
        return self.model.createData()

    # ---- configurations ---------------------------------------------------------
    def standing_configuration(self, *, stance_width_m: float = 0.0, knee_rad: float = 0.0,
                               pitch_rad: float = 0.0) -> np.ndarray:
        """Both feet on the ground, symmetric about the hip, torso pitched by ``pitch_rad``.

        The femurs are split by ``stance_width_m`` (foot-to-foot distance) with both knees
        flexed by ``knee_rad``; the hip height follows from the geometry.
        """
        lf, lt = self.params.femur.length_m, self.params.tibia.length_m
        # Leg in the torso frame with hip angle a (rel. torso) and knee k: foot at angle
        # phi_leg from the vertical with virtual leg length r.
        r = math.sqrt(lf**2 + lt**2 + 2 * lf * lt * math.cos(knee_rad))
        half = stance_width_m / 2
        if half > r:
            raise ValueError(f"stance_width_m={stance_width_m} exceeds twice the leg length {r:.3f} m")
        phi = math.asin(half / r)  # virtual leg angle from vertical (world)
        # angle of foot->knee offset: tibia goes back by knee relative to femur.
        beta = math.atan2(lt * math.sin(knee_rad), lf + lt * math.cos(knee_rad))  # foot behind femur line
        # A hip angle a (rel. torso) with world femur angle a + pitch; the foot's world
        # direction from the hip is -(a + pitch + beta) from straight down (backward positive).
        q = np.zeros(NQ)
        q[IPITCH] = pitch_rad
        # front leg (left): foot ahead of hip by half -> backward angle = -phi
        q[HIP[LEFT]] = -phi - beta - pitch_rad
        q[HIP[RIGHT]] = phi - beta - pitch_rad
        q[KNEE[LEFT]] = q[KNEE[RIGHT]] = knee_rad
        q[IZ] = r * math.cos(phi)
        return q

    # ---- kinematics -------------------------------------------------------------
    def _frame_xz(self, data: pin.Data, frame: int) -> np.ndarray:
        t = data.oMf[frame].translation
        return np.array([t[0], t[2]])

    def forward(self, data: pin.Data, q: np.ndarray, v: Optional[np.ndarray] = None) -> None:
        """Forward kinematics (and velocities if ``v``) into ``data``; call before the queries below."""
        if v is None:
            pin.framesForwardKinematics(self.model, data, q)
        else:
            pin.forwardKinematics(self.model, data, q, v)
            pin.updateFramePlacements(self.model, data)

    def foot_positions(self, data: pin.Data, q: np.ndarray) -> np.ndarray:
        """(2, 2) array: row i = (x, z) of foot i [m]."""
        self.forward(data, q)
        return np.array([self._frame_xz(data, f) for f in self.foot_frame])

    def foot_position(self, data: pin.Data, q: np.ndarray, leg: int) -> np.ndarray:
        self.forward(data, q)
        return self._frame_xz(data, self.foot_frame[leg])

    def hip_position(self, q: np.ndarray) -> np.ndarray:
        """(x, z) of the hip [m]: the base coordinates themselves."""
        return np.array([q[IX], q[IZ]])

    def torso_tip_position(self, data: pin.Data, q: np.ndarray) -> np.ndarray:
        self.forward(data, q)
        return self._frame_xz(data, self.torso_tip_frame)

    def foot_jacobian(self, data: pin.Data, q: np.ndarray, leg: int) -> np.ndarray:
        """(2, 7) Jacobian of foot ``leg``'s (x, z) in the world frame."""
        J = pin.computeFrameJacobian(self.model, data, q, self.foot_frame[leg], pin.LOCAL_WORLD_ALIGNED)
        return J[[0, 2], :]

    def foot_velocity(self, data: pin.Data, q: np.ndarray, v: np.ndarray, leg: int) -> np.ndarray:
        return self.foot_jacobian(data, q, leg) @ v

    def foot_acceleration_bias(self, data: pin.Data, q: np.ndarray, v: np.ndarray, leg: int) -> np.ndarray:
        """J_dot(q, v) v of foot ``leg``'s (x, z) [m/s^2] (the foot's acceleration at zero a)."""
        pin.forwardKinematics(self.model, data, q, v, np.zeros(NV))
        a = pin.getFrameClassicalAcceleration(self.model, data, self.foot_frame[leg], pin.LOCAL_WORLD_ALIGNED)
        return np.array([a.linear[0], a.linear[2]])

    def center_of_mass(self, data: pin.Data, q: np.ndarray, v: Optional[np.ndarray] = None):
        """CoM (x, z) [m], and its velocity [m/s] when ``v`` is given."""
        if v is None:
            c = pin.centerOfMass(self.model, data, q)
            return np.array([c[0], c[2]])
        pin.centerOfMass(self.model, data, q, v)
        return np.array([data.com[0][0], data.com[0][2]]), np.array([data.vcom[0][0], data.vcom[0][2]])

    def virtual_leg_angle(self, data: pin.Data, q: np.ndarray, leg: int) -> float:
        """theta of leg ``leg`` [rad] (module docstring)."""
        foot = self.foot_position(data, q, leg)
        return math.atan2(q[IX] - foot[0], q[IZ] - foot[1])

    def virtual_leg_angle_rate(self, data: pin.Data, q: np.ndarray, v: np.ndarray, leg: int) -> tuple[float, float]:
        """(theta [rad], theta_dot [rad/s]) of leg ``leg``."""
        foot = self.foot_position(data, q, leg)
        dx, dz = q[IX] - foot[0], q[IZ] - foot[1]
        vf = self.foot_jacobian(data, q, leg) @ v
        dvx, dvz = v[IX] - vf[0], v[IZ] - vf[1]
        r2 = dx * dx + dz * dz
        return math.atan2(dx, dz), (dz * dvx - dx * dvz) / r2

    def angular_momentum_about(self, data: pin.Data, q: np.ndarray, v: np.ndarray, point_xz: np.ndarray) -> float:
        """y angular momentum about a fixed world point [kg m^2/s] (rotor spin excluded)."""
        pin.computeCentroidalMomentum(self.model, data, q, v)
        h = data.hg  # about the CoM, world-aligned
        c = data.com[0]
        m = self.total_mass_kg
        vc = h.linear / m
        # L_P = L_G + (c - P) x m vc ; y component: r_z m vc_x - r_x m vc_z
        rx, rz = c[0] - point_xz[0], c[2] - point_xz[1]
        return float(h.angular[1] + m * (rz * vc[0] - rx * vc[2]))

    def angular_momentum_about_foot(self, data: pin.Data, q: np.ndarray, v: np.ndarray, leg: int) -> float:
        """sigma: the angular momentum about foot ``leg`` [kg m^2/s] (seed eq. 15)."""
        return self.angular_momentum_about(data, q, v, self.foot_position(data, q, leg))

    # ---- dynamics -----------------------------------------------------------------
    def mass_matrix(self, data: pin.Data, q: np.ndarray) -> np.ndarray:
        """D_e(q) (7x7, symmetric), including the reflected rotor inertia on the joints."""
        return symmetric_from_upper(pin.crba(self.model, data, q))

    def nonlinear_effects(self, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C_e(q, v) v + G_e(q)."""
        return pin.nonLinearEffects(self.model, data, q, v).copy()

    def gravity(self, data: pin.Data, q: np.ndarray) -> np.ndarray:
        return pin.computeGeneralizedGravity(self.model, data, q).copy()

    def kinetic_energy(self, data: pin.Data, q: np.ndarray, v: np.ndarray) -> float:
        """0.5 v^T D_e v [J] (with rotor inertia)."""
        return 0.5 * float(v @ self.mass_matrix(data, q) @ v)

    def potential_energy(self, data: pin.Data, q: np.ndarray) -> float:
        """m g z_com [J], zero at the ground."""
        return self.total_mass_kg * self.params.gravity_mps2 * float(self.center_of_mass(data, q)[1])


def load_installed_model(params: Optional[RabbitParameters] = None) -> RabbitModel:
    """The model from the installed ``share/rabbit_description/urdf/rabbit.urdf``."""
    return RabbitModel(params, urdf_path=installed_urdf_path())
