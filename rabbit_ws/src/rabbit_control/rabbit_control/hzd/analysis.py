"""HZD analysis of a gait: existence and stability of the periodic orbit and its figures.

From a Gait (alpha, theta_plus, theta_minus) and the nominal model:

    V_zero(theta) = - int_{theta_plus}^{theta} I(xi) m g x_c(xi) dxi         (seed, after eq. 17)
    sigma^2/2 + V_zero(theta) = const over a step                           (seed eq. 15)
    sigma+ = delta_zero sigma-                                              (seed eq. 16)
    fixed point: sigma*^2 = -2 V_zero(theta_minus) / (1 - delta_zero^2)
    exists  <=> delta^2 != 1 and delta^2/(1-delta^2) V_zero(theta_minus) + V_max < 0   (seed eq. 17)
    stable  <=> exists and 0 < delta^2 < 1                                  (seed eq. 18)

In zeta = sigma^2/2 the restricted Poincaré map (seed Fig. 12d) is affine,
zeta-_{k+1} = delta^2 zeta-_k - V_zero(theta_minus), valid while delta^2 zeta-_k > V_max.

Along the orbit: theta_dot = sigma/I, time t(theta) = int I/sigma dtheta, the constraint
torques u*(theta) and the stance-foot reaction (F_T, F_N) (``zero_dynamics``), the cost
J = (1/step length) int |u*|^2 dt (seed eq. 20), the swing-foot path and the knees.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from rabbit_description.model import RabbitModel
from rabbit_control.errors import GaitError
from rabbit_control.hzd.gait import Gait
from rabbit_control.hzd.impact import ImpactOnSurface, impact_on_surface, invariance_residuals
from rabbit_control.hzd.outputs import VirtualLegGeometry
from rabbit_control.hzd.quadrature import chebyshev_grid
from rabbit_control.hzd.surface import surface_points
from rabbit_control.hzd.zero_dynamics import SurfaceDynamics, surface_dynamics

ORBIT_FIGURES = ("speed_mps", "step_period_s", "cost_J", "peak_torque_nm", "min_normal_force_n", "max_friction_ratio",
                 "sigma_minus", "min_theta_dot_rps", "impact_normal_impulse_ns", "touchdown_velocity_z_mps",
                 "liftoff_velocity_z_mps")
DEFAULT_GRID = 40        # Chebyshev intervals for design (41 nodes)
VERIFY_GRID = 96         # for re-analysis of files and plots


@dataclass(frozen=True)
class Floors:
    """Lower bounds that keep the figures finite and moderate where no orbit exists.

    A real orbit never meets them in a design (its constraints keep sigma, I and the step
    length far above); they only let the optimiser see bounded values while it is still
    outside the feasible set. Reporting uses ``REPORT_FLOORS`` (negligible).
    """

    sigma: float = 1e-3        # [kg m^2/s]
    inertia: float = 1e-9      # [kg m^2]
    step_length: float = 1e-9  # [m]


REPORT_FLOORS = Floors()
DESIGN_FLOORS = Floors(sigma=1.0, inertia=1.0, step_length=0.05)


@dataclass(frozen=True)
class GaitAnalysis:
    """Figures and sampled curves of a gait's periodic orbit on the nominal model."""

    gait: Gait
    dynamics: SurfaceDynamics
    impact: ImpactOnSurface
    # zero dynamics (seed eq. 15-18)
    v_zero: np.ndarray           # (N,) V_zero(theta) [kg^2 m^4/s^2]
    v_zero_max: float
    v_zero_minus: float          # V_zero(theta_minus)
    delta_zero: float
    sigma_minus_sq: float        # sigma*^2 from the fixed-point formula (negative: no orbit)
    sigma: np.ndarray            # (N,) sigma(theta) on the orbit [kg m^2/s] (floored where it would be imaginary)
    sigma_sq: np.ndarray         # (N,) sigma^2 along the orbit (negative where the orbit does not reach)
    theta_dot: np.ndarray        # (N,) [rad/s]
    time_s: np.ndarray           # (N,) time since impact [s]
    u_star: np.ndarray           # (N, 4) constraint torques [N m], order st hip, st knee, sw hip, sw knee
    ground_force: np.ndarray     # (N, 2) stance-foot (F_T, F_N) [N]
    step_length_m: float
    step_period_s: float
    cost_J: float                # (1/step length) int |u*|^2 dt [N^2 m s]
    invariance: tuple            # (position (4,), velocity (4,), theta_plus) residuals
    extras: dict = field(default_factory=dict)

    # ---- sampled curves -----------------------------------------------------------
    @property
    def theta(self) -> np.ndarray:
        return self.dynamics.points.theta

    @property
    def s(self) -> np.ndarray:
        return self.dynamics.points.s

    @property
    def hd(self) -> np.ndarray:
        """(4, N) virtual constraints [rad]."""
        return self.dynamics.points.hd

    @property
    def swing_foot_height_m(self) -> np.ndarray:
        return self.dynamics.swing_foot[:, 1]

    @property
    def friction_ratio(self) -> np.ndarray:
        return self.ground_force[:, 0] / self.ground_force[:, 1]

    @property
    def delta_zero_sq(self) -> float:
        return self.delta_zero**2

    @property
    def exists(self) -> bool:
        """Seed eq. (17)."""
        d2 = self.delta_zero_sq
        if d2 == 1.0:
            return False
        return bool(d2 / (1.0 - d2) * self.v_zero_minus + self.v_zero_max < 0.0)

    @property
    def stable(self) -> bool:
        """Seed eq. (18)."""
        return self.exists and 0.0 < self.delta_zero_sq < 1.0

    @property
    def sigma_minus(self) -> float:
        """sigma* [kg m^2/s], the angular momentum just before impact on the orbit (nan if none)."""
        return math.sqrt(self.sigma_minus_sq) if self.sigma_minus_sq > 0 else float("nan")

    @property
    def speed_mps(self) -> float:
        return self.step_length_m / self.step_period_s

    @property
    def peak_torque_nm(self) -> float:
        return float(np.max(np.abs(self.u_star)))

    @property
    def min_normal_force_n(self) -> float:
        return float(np.min(self.ground_force[:, 1]))

    @property
    def max_friction_ratio(self) -> float:
        return float(np.max(np.abs(self.friction_ratio)))

    def v_zero_at(self, theta: np.ndarray) -> np.ndarray:
        """V_zero at any theta in [theta_plus, theta_minus] (Chebyshev interpolation of the grid)."""
        s = (np.atleast_1d(theta) - self.gait.theta_plus) / (self.gait.theta_minus - self.gait.theta_plus)
        return chebyshev_grid(self.theta.shape[0] - 1).interpolation_matrix(s) @ self.v_zero

    # ---- the restricted Poincaré map (seed Fig. 12d) ----------------------------------
    def poincare_map(self, sigma_minus: float) -> float:
        """sigma-_{k+1} from sigma-_k [kg m^2/s]; nan when the step does not reach theta_minus."""
        zeta_plus = 0.5 * (self.delta_zero * sigma_minus) ** 2
        if not zeta_plus > self.v_zero_max:
            return float("nan")
        return math.sqrt(2.0 * (zeta_plus - self.v_zero_minus))

    def figures(self) -> dict:
        """The figures a gait file records (gait.FIGURE_KEYS).

        Without a periodic orbit (seed eq. 17 fails) the figures of the orbit (speed,
        period, torques, forces, impact velocities) are NaN; the geometric ones remain.
        """
        figs = self._all_figures()
        if not self.exists:
            figs.update({k: float("nan") for k in ORBIT_FIGURES})
        return figs

    def _all_figures(self) -> dict:
        imp = self.impact
        rate = self.sigma_minus / imp.sigma_minus_rate if self.sigma_minus_sq > 0 else float("nan")
        return {
            "speed_mps": self.speed_mps,
            "step_length_m": self.step_length_m,
            "step_period_s": self.step_period_s,
            "delta_zero_sq": self.delta_zero_sq,
            "exists": self.exists,
            "stable": self.stable,
            "cost_J": self.cost_J,
            "peak_torque_nm": self.peak_torque_nm,
            "min_normal_force_n": self.min_normal_force_n,
            "max_friction_ratio": self.max_friction_ratio,
            "sigma_minus": self.sigma_minus,
            "v_zero_minus": self.v_zero_minus,
            "v_zero_max": self.v_zero_max,
            "min_theta_dot_rps": float(np.min(self.theta_dot)),
            "min_mid_step_clearance_m": self.extras["min_mid_step_clearance_m"],
            "min_knee_rad": self.extras["min_knee_rad"],
            "max_knee_rad": self.extras["max_knee_rad"],
            "impact_normal_impulse_ns": float(imp.impulse[1] * rate),
            "impact_friction_ratio": float(abs(imp.impulse[0] / imp.impulse[1])),
            "touchdown_velocity_z_mps": float(imp.swing_velocity_minus[1] * rate),
            "liftoff_velocity_z_mps": float(imp.lift_velocity_plus[1] * rate),
        }


def geometry_of(rabbit: RabbitModel) -> VirtualLegGeometry:
    return VirtualLegGeometry(rabbit.params.femur.length_m, rabbit.params.tibia.length_m)


def analyze_gait(gait: Gait, rabbit: Optional[RabbitModel] = None, *, n_grid: int = DEFAULT_GRID,
                 data=None, floors: Floors = REPORT_FLOORS) -> GaitAnalysis:
    """The HZD analysis of ``gait`` on ``rabbit`` (default: the parameter file's model)."""
    rabbit = rabbit if rabbit is not None else RabbitModel()
    data = data if data is not None else rabbit.create_data()
    geom = geometry_of(rabbit)
    grid = chebyshev_grid(n_grid)
    tp, tm = gait.theta_plus, gait.theta_minus
    span = tm - tp
    pts = surface_points(geom, gait.alpha, tp, tm, tp + span * grid.x)
    dyn = surface_dynamics(rabbit, data, pts)
    imp = impact_on_surface(rabbit, data, geom, gait.alpha, tp, tm)

    mg = dyn.mass_kg * dyn.gravity_mps2
    v_zero = -span * (grid.cumulative @ (dyn.inertia * mg * dyn.com_x))
    fine = np.linspace(0.0, 1.0, 8 * n_grid + 1)
    v_max = float(max(np.max(grid.interpolation_matrix(fine) @ v_zero), np.max(v_zero)))
    v_minus = float(v_zero[-1])
    delta = imp.delta_zero
    d2 = delta * delta
    sigma_minus_sq = -2.0 * v_minus / (1.0 - d2) if d2 != 1.0 else float("inf")
    sigma_sq = d2 * sigma_minus_sq - 2.0 * v_zero     # sigma^2 = sigma+^2 - 2 V_zero(theta)
    sigma = np.sqrt(np.maximum(sigma_sq, floors.sigma**2))
    theta_dot = sigma / np.maximum(dyn.inertia, floors.inertia)
    time_s = span * (grid.cumulative @ (1.0 / theta_dot))
    u = dyn.constraint_torque(theta_dot)
    force = dyn.ground_force(theta_dot)
    step_length = float(dyn.swing_foot[-1, 0] - pts.foot_x_m)
    cost = float(span * (grid.weights @ (np.sum(u * u, axis=1) / theta_dot)) / max(step_length, floors.step_length))

    s = pts.s
    mid = (s >= 0.4) & (s <= 0.6)
    knees = pts.hd[[1, 3]]
    (r_st, r_sw), _, _ = geom.leg_length_derivatives(gait.alpha[[1, 3], -1])
    extras = {
        # how far the swing leg could still extend at impact [m] (both feet on the ground: >= 0)
        "reach_m": float(r_sw - r_st * math.cos(tm)),
        "min_mid_step_clearance_m": float(np.min(dyn.swing_foot[mid, 1])) if mid.any() else float("nan"),
        "min_knee_rad": float(np.min(knees)),
        "max_knee_rad": float(np.max(knees)),
    }
    return GaitAnalysis(
        gait=gait, dynamics=dyn, impact=imp, v_zero=v_zero, v_zero_max=v_max, v_zero_minus=v_minus,
        delta_zero=delta, sigma_minus_sq=sigma_minus_sq, sigma=sigma, sigma_sq=sigma_sq, theta_dot=theta_dot,
        time_s=time_s, u_star=u, ground_force=force, step_length_m=step_length,
        step_period_s=float(time_s[-1]), cost_J=cost,
        invariance=invariance_residuals(imp, gait.alpha, tp, tm), extras=extras)


FIGURE_RTOL = 1e-6      # recorded figures vs re-analysis (same grid: they agree to rounding)
INVARIANCE_TOL = 1e-8   # [rad], [rad/rad], [m]


def check_fingerprint(gait: Gait, rabbit: RabbitModel) -> None:
    """Raises GaitError unless ``gait`` was designed on ``rabbit``'s parameters."""
    fp = rabbit.params.fingerprint()
    if gait.model_fingerprint != fp:
        raise GaitError(f"{gait.source}: designed on a model with fingerprint {gait.model_fingerprint}, but this "
                        f"model's is {fp}; redesign it with `rabbit gait design` for this parameter file")


def verify_gait(gait: Gait, rabbit: RabbitModel, *, n_grid: int = VERIFY_GRID) -> GaitAnalysis:
    """Re-analyse ``gait`` on ``rabbit`` and refuse it unless it is what its file says.

    Raises:
        GaitError: designed on another model (fingerprint), Z not impact invariant, the
            swing foot off the ground at theta_minus, or recorded figures missing or
            different from the re-analysis; the message lists every discrepancy.
    """
    where = gait.source
    check_fingerprint(gait, rabbit)
    a = analyze_gait(gait, rabbit, n_grid=n_grid)
    problems = gait_problems(a)
    if problems:
        raise GaitError(f"{where}: gait {gait.name!r} fails re-analysis on this model: " + "; ".join(problems)
                        + ". Re-run `rabbit gait analyze` to see the figures, or redesign the gait")
    return a


def gait_problems(a: GaitAnalysis) -> list[str]:
    """What is wrong with the analysed gait's file: invariance, ground contact, recorded figures."""
    problems = []
    foot_z = float(a.impact.swing_foot_minus[1])
    if abs(foot_z) > INVARIANCE_TOL:
        problems.append(f"the swing foot is {foot_z:+.3e} m from the ground at theta_minus (must touch it)")
    pos, vel, dtheta = a.invariance
    if abs(dtheta) > INVARIANCE_TOL:
        problems.append(f"theta_plus_rad differs by {dtheta:+.3e} rad from the new stance leg's angle at impact")
    if np.max(np.abs(pos)) > INVARIANCE_TOL:
        problems.append(f"not impact invariant: alpha_0 differs from the relabelled alpha_M by up to "
                        f"{np.max(np.abs(pos)):.3e} rad")
    if np.max(np.abs(vel)) > INVARIANCE_TOL * 100:
        problems.append(f"not impact invariant: alpha_1 differs from the post-impact velocity by up to "
                        f"{np.max(np.abs(vel)):.3e} rad/rad in d hd/d theta")
    return problems + _figure_mismatches(a.gait.figures, a.figures())


def _figure_mismatches(recorded: dict, computed: dict) -> list[str]:
    out = []
    for key, value in computed.items():
        if key not in recorded:
            out.append(f"figure '{key}' is missing")
            continue
        got = recorded[key]
        if isinstance(value, bool):
            if got is not value:
                out.append(f"figure '{key}' is {got!r} in the file, {value} by re-analysis")
            continue
        try:
            got = float(got)
        except (TypeError, ValueError):
            out.append(f"figure '{key}' is not a number ({got!r})")
            continue
        if math.isnan(value) and math.isnan(got):
            continue
        if not abs(got - value) <= FIGURE_RTOL * max(1.0, abs(value)):
            out.append(f"figure '{key}' is {got:.9g} in the file, {value:.9g} by re-analysis")
    return out
