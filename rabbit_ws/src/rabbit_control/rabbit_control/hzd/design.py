"""Gait design by optimisation over the free Bézier coefficients (seed eq. 20).

    minimise J(a) = (1/step length) int_0^T |u*(t, a)|^2 dt

subject to an exponentially stable orbit with margin (seed eq. 17, 18), the average
speed asked (and the step length if asked), contact conditions along the step and at
impact, actuator limits, swing-foot clearance and knee limits.

Free parameters (``GaitParametrisation``), for Bézier degree M:
    the end-of-step configuration (theta_minus, torso pitch, stance knee, swing knee)
    -> alpha_M and theta_plus with both feet on the ground (``impact.end_of_step``);
    alpha_2 .. alpha_{M-1} of the four outputs.
alpha_0 and alpha_1 follow from impact invariance (``impact.impose_impact_invariance``),
so every candidate is a gait on an impact-invariant Z with the swing foot exactly on
the ground at theta_minus.

The optimiser is scipy's SLSQP with central-difference derivatives of one vector
(objective and all constraints), deterministic for a given start.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping, Optional

import numpy as np
from scipy.optimize import minimize

from rabbit_description.model import RabbitModel
from rabbit_description.parameters import RabbitParameters
from rabbit_control.errors import DesignError
from rabbit_control.hzd.analysis import DEFAULT_GRID, DESIGN_FLOORS, VERIFY_GRID, GaitAnalysis, analyze_gait, geometry_of
from rabbit_control.hzd.bezier import bezier
from rabbit_control.hzd.gait import Gait
from rabbit_control.hzd.impact import end_of_step, impose_impact_invariance

N_END = 4  # theta_minus, pitch, stance knee, swing knee at impact
FD_STEP = 1e-5  # [rad] central-difference step on the free parameters


@dataclass(frozen=True)
class DesignSpec:
    """What a gait must achieve; every limit is a constraint of the optimisation."""

    speed_mps: float
    step_length_m: Optional[float] = None      # None: free within step_length_range_m
    step_length_range_m: tuple = (0.25, 0.50)
    name: str = "gait"
    mu: float = 0.6                            # ground friction coefficient
    friction_margin: float = 0.1               # |F_T/F_N| <= mu - margin, along the step and at impact
    max_torque_nm: float = 100.0               # peak |u*|
    min_normal_force_n: float = 60.0           # F_N along the step
    clearance_m: float = 0.04                  # swing foot height for s in [0.4, 0.6]
    knee_margin_rad: float = 0.05              # from the parameter file's knee limits
    delta_sq_range: tuple = (0.05, 0.85)       # 0 < delta_zero^2 < 1 with margins (seed eq. 18)
    sigma_reserve: float = 0.3                 # sigma(theta) >= reserve * sigma* over the step (eq. 17 with margin)
    min_foot_speed_mps: float = 0.05           # lift-off up and touchdown down at least this fast
    min_reach_m: float = 0.005                 # the swing leg is not fully stretched at impact
    bezier_degree: int = 6
    n_grid: int = DEFAULT_GRID
    max_iterations: int = 200

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_mapping(cls, doc: Mapping[str, Any], where: str = "<design>") -> "DesignSpec":
        """The spec recorded in a gait file's ``design`` section."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(doc) - names)
        if unknown:
            raise DesignError(f"{where}: unknown design fields {unknown}; known: {sorted(names)}")
        if "speed_mps" not in doc:
            raise DesignError(f"{where}: design field 'speed_mps' is missing")
        values = {k: tuple(v) if isinstance(v, list) else v for k, v in doc.items()}
        return cls(**values)

    def check(self) -> None:
        if not (math.isfinite(self.speed_mps) and 0.1 <= self.speed_mps <= 2.0):
            raise DesignError(f"speed {self.speed_mps} m/s is outside the walking range [0.1, 2.0] m/s")
        if self.step_length_m is not None and not 0.1 <= self.step_length_m <= 0.7:
            raise DesignError(f"step length {self.step_length_m} m is outside [0.1, 0.7] m")
        if not 0.0 < self.mu - self.friction_margin:
            raise DesignError(f"mu ({self.mu}) must exceed the friction margin ({self.friction_margin})")
        if not self.max_torque_nm > 0:
            raise DesignError(f"max torque must be positive, got {self.max_torque_nm} N m")
        if not 8 <= self.n_grid <= 400:
            raise DesignError(f"the design grid must have 8 to 400 intervals, got {self.n_grid}")
        if self.bezier_degree < 3:
            raise DesignError(f"Bézier degree must be >= 3, got {self.bezier_degree}")


def clearance_envelope(s: np.ndarray, clearance_m: float) -> np.ndarray:
    """Required swing-foot height [m]: clearance_m on s in [0.4, 0.6], a parabola to 0 at the ends."""
    return clearance_m * np.minimum(1.0, s * (1.0 - s) / 0.24)


class GaitParametrisation:
    """Free vector p <-> impact-invariant gait with the swing foot on the ground at impact."""

    def __init__(self, rabbit: RabbitModel, degree: int, name: str = "gait") -> None:
        self.rabbit = rabbit
        self.data = rabbit.create_data()
        self.geometry = geometry_of(rabbit)
        self.M = degree
        self.name = name
        self.size = N_END + 4 * (degree - 2)

    def gait(self, p: np.ndarray) -> Gait:
        """The gait of the free vector ``p``."""
        M = self.M
        th_m, pitch, k_st, k_sw = p[:N_END]
        alpha_m, th_p, _ = end_of_step(self.geometry, th_m, pitch, k_st, k_sw)
        alpha = np.zeros((4, M + 1))
        alpha[:, M] = alpha_m
        alpha[:, 2:M] = np.reshape(p[N_END:], (4, M - 2))
        alpha, _ = impose_impact_invariance(self.rabbit, self.data, self.geometry, alpha, th_p, th_m)
        return Gait(name=self.name, alpha=alpha, theta_plus=th_p, theta_minus=th_m,
                    model_fingerprint=self.rabbit.params.fingerprint())

    def vector(self, gait: Gait) -> np.ndarray:
        """The free vector of an existing gait of the same degree (e.g. a library gait as a start)."""
        if gait.degree != self.M:
            raise DesignError(f"gait {gait.name!r} has Bézier degree {gait.degree}, the design uses {self.M}")
        a = gait.alpha
        M = self.M
        (beta_st,), _, _ = self.geometry.knee_offset_derivatives(np.array([a[1, M]]))
        pitch = gait.theta_minus - a[0, M] - beta_st
        return np.concatenate([[gait.theta_minus, pitch, a[1, M], a[3, M]], a[:, 2:M].ravel()])

    def bounds(self) -> list[tuple[float, float]]:
        lim = self.rabbit.params
        ends = [(0.05, 0.6), (-0.4, 0.6), (lim.knee_min_rad, lim.knee_max_rad), (lim.knee_min_rad, lim.knee_max_rad)]
        return ends + [(-3.0, 3.0)] * (self.size - N_END)


def constraint_groups(spec: DesignSpec, analysis: GaitAnalysis, params: RabbitParameters) -> tuple[dict, dict]:
    """(equalities, inequalities): named arrays, == 0 and >= 0 respectively, scaled to order one.

    ``params`` supplies the joint limits (the parameter file's).
    """
    a = analysis
    eq = {"speed": np.array([(a.speed_mps - spec.speed_mps) / 0.1])}
    length_range = []
    if spec.step_length_m is not None:
        eq["step_length"] = np.array([(a.step_length_m - spec.step_length_m) / 0.05])
    else:
        lo_l, hi_l = spec.step_length_range_m
        length_range = [(a.step_length_m - lo_l) / 0.05, (hi_l - a.step_length_m) / 0.05]
    ratio = spec.mu - spec.friction_margin
    lo, hi = spec.delta_sq_range
    d2 = a.delta_zero_sq
    F, u, s = a.ground_force, a.u_star, a.s
    interior = (s > 1e-9) & (s < 1 - 1e-9)
    knees = a.hd[[1, 3]].ravel()
    imp = a.impact
    kmin, kmax = params.knee_min_rad, params.knee_max_rad
    hips = a.hd[[0, 2]].ravel()
    th_dot_minus = max(float(a.theta_dot[-1]), 1e-3)
    ineq = {
        # seed eq. (18) with margins; eq. (17) with margin: sigma stays above a reserve
        "step_length_range": np.array(length_range),
        "delta_zero_sq": np.array([(d2 - lo) * 10.0, (hi - d2) * 10.0]),
        "fixed_point": np.array([a.sigma_minus_sq / 100.0]),
        "sigma_reserve": a.sigma_sq / max(a.sigma_minus_sq, 1e-6) - spec.sigma_reserve**2,
        "inertia": a.dynamics.inertia - 1.0,
        "normal_force": (F[:, 1] - spec.min_normal_force_n) / 100.0,
        "friction": np.concatenate([ratio * F[:, 1] - F[:, 0], ratio * F[:, 1] + F[:, 0]]) / 100.0,
        "torque": (1.0 - (u / spec.max_torque_nm) ** 2).ravel(),
        "clearance": (a.swing_foot_height_m[interior] - clearance_envelope(s[interior], spec.clearance_m)) / 0.01,
        "knee_min": (knees - kmin - spec.knee_margin_rad) * 10.0,
        "knee_max": (kmax - spec.knee_margin_rad - knees) * 10.0,
        "hip_range": np.concatenate([hips - params.hip_min_rad, params.hip_max_rad - hips]) * 10.0,
        "reach": np.array([(a.extras["reach_m"] - spec.min_reach_m) / 0.01]),
        "forward_impact": np.array([imp.theta_dot_plus_rate - 0.3]),
        # impact impulse per unit theta_dot- (theta_dot- > 0 on a forward orbit)
        "impact_impulse": np.array([imp.impulse[1], ratio * imp.impulse[1] - imp.impulse[0],
                                    ratio * imp.impulse[1] + imp.impulse[0]]),
        "liftoff": np.array([(imp.lift_velocity_plus[1] - spec.min_foot_speed_mps / th_dot_minus) * 10.0]),
        "touchdown": np.array([(-imp.swing_velocity_minus[1] - spec.min_foot_speed_mps / th_dot_minus) * 10.0]),
    }
    return eq, ineq


def violations(spec: DesignSpec, analysis: GaitAnalysis, params: RabbitParameters, *,
               tolerance: float = 1e-6) -> dict[str, float]:
    """The constraints of ``spec`` that ``analysis`` violates: name -> worst scaled violation."""
    eq, ineq = constraint_groups(spec, analysis, params)
    bad = {k: float(np.max(np.abs(v))) for k, v in eq.items() if np.max(np.abs(v)) > tolerance}
    bad.update({k: float(-np.min(v)) for k, v in ineq.items() if v.size and np.min(v) < -tolerance})
    return bad


def constraint_values(spec: DesignSpec, analysis: GaitAnalysis, params: RabbitParameters) -> tuple[np.ndarray, np.ndarray]:
    """(equalities == 0, inequalities >= 0) as flat vectors for the optimiser."""
    eq, ineq = constraint_groups(spec, analysis, params)
    return np.concatenate(list(eq.values())), np.concatenate(list(ineq.values()))


@dataclass
class DesignResult:
    """The designed gait (figures and spec attached), its analysis and how the optimiser ended."""

    gait: Gait
    analysis: GaitAnalysis
    feasible: bool
    message: str
    iterations: int
    evaluations: int
    elapsed_s: float
    worst_violation: float
    history: list = field(default_factory=list)   # per iteration: (J [N^2 m s], worst scaled violation)


class _Problem:
    """Objective and constraints of one design, memoised on p, with one shared FD Jacobian."""

    def __init__(self, spec: DesignSpec, param: GaitParametrisation, cost_scale: float) -> None:
        self.spec, self.param = spec, param
        self.cost_scale = cost_scale
        self._key = None
        self._jkey = None
        self.evaluations = 0

    def _eval(self, p: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        gait = self.param.gait(p)
        a = analyze_gait(gait, self.param.rabbit, n_grid=self.spec.n_grid, data=self.param.data, floors=DESIGN_FLOORS)
        eq, ineq = constraint_values(self.spec, a, self.param.rabbit.params)
        self.n_eq = eq.shape[0]
        return np.concatenate([[a.cost_J / self.cost_scale], eq, ineq])

    def values(self, p: np.ndarray) -> np.ndarray:
        key = p.tobytes()
        if key != self._key:
            self._val = self._eval(p)
            self._key = key
        return self._val

    def jacobian(self, p: np.ndarray) -> np.ndarray:
        """Central differences: forward ones (error ~ h) left SLSQP cycling near the optimum."""
        key = p.tobytes()
        if key != self._jkey:
            J = np.empty((self.values(p).shape[0], p.shape[0]))
            for i in range(p.shape[0]):
                h = FD_STEP * max(1.0, abs(p[i]))
                up, down = p.copy(), p.copy()
                up[i] += h
                down[i] -= h
                J[:, i] = (self._eval(up) - self._eval(down)) / (2 * h)
            self._jac = J
            self._jkey = key
        return self._jac

    def scipy_constraints(self) -> list[dict]:
        n_eq = self.n_eq
        return [
            {"type": "eq", "fun": lambda p: self.values(p)[1:1 + n_eq], "jac": lambda p: self.jacobian(p)[1:1 + n_eq]},
            {"type": "ineq", "fun": lambda p: self.values(p)[1 + n_eq:], "jac": lambda p: self.jacobian(p)[1 + n_eq:]},
        ]


def initial_guess(spec: DesignSpec, rabbit: RabbitModel) -> np.ndarray:
    """A hand-built walking motion of the asked step length as a free vector (deterministic).

    Torso leaning slightly forward, stance knee slightly flexed, the swing knee folding
    to about 1 rad mid-step while the swing hip carries the foot from behind to ahead;
    the Bézier coefficients are the least-squares fit of those curves.
    """
    param = GaitParametrisation(rabbit, spec.bezier_degree)
    geom = param.geometry
    M = spec.bezier_degree
    length = spec.step_length_m if spec.step_length_m is not None else 0.3 + 0.12 * spec.speed_mps
    k_st, k_sw = 0.20, 0.30
    pitch = 0.05 + 0.08 * spec.speed_mps
    r = geom.leg_length_derivatives(np.array([0.25]))[0][0]
    th_m = math.asin(min(length / (2 * r), 0.9))
    alpha_m, th_p, _ = end_of_step(geom, th_m, pitch, k_st, k_sw)
    s = np.linspace(0.0, 1.0, 50)
    th = th_p + (th_m - th_p) * s
    knee_st = k_sw + (k_st - k_sw) * s + 0.1 * np.sin(np.pi * s)
    beta, _, _ = geom.knee_offset_derivatives(knee_st)
    hip_st = th - pitch - beta
    knee_sw = k_st + (k_sw - k_st) * s + 0.8 * np.sin(np.pi * s) ** 1.5
    hip_sw = alpha_m[0] + (alpha_m[2] - alpha_m[0]) * (3 * s**2 - 2 * s**3)
    basis = bezier(np.eye(M + 1), s).T   # (50, M+1) Bernstein basis
    alpha = np.linalg.lstsq(basis, np.vstack([hip_st, knee_st, hip_sw, knee_sw]).T, rcond=None)[0].T
    return np.concatenate([[th_m, pitch, k_st, k_sw], alpha[:, 2:M].ravel()])


def design_gait(spec: DesignSpec, rabbit: Optional[RabbitModel] = None, *, start: Optional[Gait] = None,
                progress: Optional[Callable[[str], None]] = None,
                on_iteration: Optional[Callable[[int, float, float, int], None]] = None) -> DesignResult:
    """Optimise a gait for ``spec`` from ``start`` (a gait of the same degree) or the hand-built guess.

    After each SLSQP iteration: ``progress`` gets a text line, ``on_iteration`` (iteration, J,
    worst scaled violation, analyses so far) -- what a ``ProgressLine`` of at most
    ``spec.max_iterations`` iterations shows.

    The result says whether the optimum is ``feasible`` (every constraint met on the
    design grid and a stable orbit); its gait carries the figures of the finer
    verification grid and the spec.

    Raises:
        DesignError: the specification is invalid.
    """
    spec.check()
    rabbit = rabbit if rabbit is not None else RabbitModel()
    param = GaitParametrisation(rabbit, spec.bezier_degree, spec.name)
    p0 = param.vector(start) if start is not None else initial_guess(spec, rabbit)
    g0 = param.gait(p0)
    cost0 = analyze_gait(g0, rabbit, n_grid=spec.n_grid, data=param.data, floors=DESIGN_FLOORS).cost_J
    problem = _Problem(spec, param, cost_scale=max(abs(cost0), 1.0))
    problem.values(p0)
    t0 = time.perf_counter()
    history: list = []

    def callback(p: np.ndarray) -> None:
        v = problem.values(p)
        worst = _worst(v, problem.n_eq)
        history.append((float(v[0] * problem.cost_scale), worst))
        if progress is not None:
            progress(f"iter {len(history):3d}  J={v[0] * problem.cost_scale:10.2f}  worst violation={worst:.2e}")
        if on_iteration is not None:
            on_iteration(len(history), history[-1][0], worst, problem.evaluations)

    res = minimize(lambda p: problem.values(p)[0], p0, jac=lambda p: problem.jacobian(p)[0], method="SLSQP",
                   bounds=param.bounds(), constraints=problem.scipy_constraints(), callback=callback,
                   options={"maxiter": spec.max_iterations, "ftol": 1e-7})
    elapsed = time.perf_counter() - t0
    gait = param.gait(res.x)
    worst = _worst(problem.values(res.x), problem.n_eq)
    # the file records the figures of the finer verification grid (what load_gait re-computes)
    analysis = analyze_gait(gait, rabbit, n_grid=VERIFY_GRID, data=param.data)
    feasible = worst <= 1e-5 and analysis.stable
    gait = replace(gait, figures=analysis.figures(), design=spec.to_dict())
    return DesignResult(gait=gait, analysis=analysis, feasible=feasible, message=str(res.message),
                        iterations=int(res.nit), evaluations=problem.evaluations, elapsed_s=elapsed,
                        worst_violation=worst, history=history)


def _worst(values: np.ndarray, n_eq: int) -> float:
    """The largest constraint violation (scaled units) of a value vector."""
    eq = np.abs(values[1:1 + n_eq])
    ineq = np.maximum(-values[1 + n_eq:], 0.0)
    return float(max(eq.max(initial=0.0), ineq.max(initial=0.0)))
