"""Sensor faults detected where RABBIT's sensors are redundant (issue 13 item 2; rclpy-free).

Two redundancies of the seed's maximal sensor set (seed p. 129-131) are checked, each by a
small scalar detector the cores call from their per-cycle step (no allocation per cycle; a
fault is a rare event and only then is an object built):

(a) :class:`TorsoBoomCheck` -- the estimator's. In single support, with the stance foot pinned
    on the ground, the hip height is measured twice: by the boom pitch encoder, and by the
    kinematics of the stance leg (joint encoders + torso encoder). A torso-encoder error
    ``delta`` (measured pitch = true + delta) rotates the whole kinematic chain about the hip,
    so the kinematic height is off by ``fx * delta`` (fx = stance foot x - hip x): with
    ``e = boom height - kinematic height`` and the regressor ``a = hip x - stance foot x``,

        e = b + a * delta          (b: a boom pitch encoder / hip height offset)

    The detector fits (b, delta) by recursive least squares with exponential forgetting over
    about ``window`` samples (the stance foot runs from ahead of the hip to behind it, so
    ``a`` sweeps about +-0.2 m every step and the two parameters separate). A torso error is
    invisible at mid-stance (a = 0) and plain height disagreement is a poor statistic; the
    fitted delta is the torso error itself, in rad. A fault is declared when |delta| exceeds
    ``tol_rad`` (-> "torso_encoder") or |b| exceeds ``tol_m`` (-> "boom_pitch_encoder") on
    ``persistence`` consecutive fits. The fit only decides when the regressor's spread in the
    window is at least ``min_spread_m`` (otherwise delta and b are not separable).
    A stance-leg joint-encoder error that both of that joint's encoders share looks alike
    (it rotates the stance leg alone); the motor/joint check cannot see it either.

(b) :class:`MotorJointCheck` -- the driver's. Each actuated joint has an incremental motor
    encoder (250 counts/rev x 50 gear = 12500 counts per joint revolution, 0.503 mrad) and an
    absolute joint encoder (8192 counts/rev, 0.767 mrad); the driver aligns the motor angles on
    the first sample. Their difference r = motor - joint is pure quantisation while both are
    healthy: |r| < 0.503 (incremental floor difference) + 0.767 (joint rounding, now and at the
    alignment) = 1.27 mrad. A lost motor count, a slipping or stuck joint encoder, belt slip
    shows as |r| > ``tol_rad`` on one joint for ``persistence`` consecutive samples, named by
    joint; a residual that stayed constant over the persistence run is called a step (lost
    motor counts or a joint-encoder jump), one that kept moving a slip (joint encoder stuck or
    slipping, or gear/belt slip).

Reactions (documented per fault; the flag is always given):
- torso_encoder: flag (diagnostics, offline summary) and *degrade*: every later estimate
  carries ``sensor_fault = "torso_encoder"`` and an inconsistent estimate names the torso
  encoder instead of "wrong stance leg?". A controlled stop is left to the caller (the
  commutation's stop request); the estimate's torso angle is not replaced.
- boom_pitch_encoder: flag and degrade as above ("boom_pitch_encoder"); the boom is only the
  cross-check of the hip height (the estimate's hip comes from the kinematics), so control is
  not affected, but the height consistency check can no longer be trusted.
- motor_joint_encoder:<joint>: flag only. The default position source is the joint encoder,
  so a lost motor count does not reach control; which of the two encoders is wrong is not
  decidable from two (the detail says which is likelier).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import List, Optional

JOINTS4 = ("left_hip", "left_knee", "right_hip", "right_knee")
TORSO = "torso_encoder"
BOOM = "boom_pitch_encoder"
MOTOR_JOINT = "motor_joint_encoder"

REACTIONS = {
    TORSO: "flag + estimate marked degraded (sensor_fault); torso angle not replaced",
    BOOM: "flag + estimate marked degraded (sensor_fault); hip height check untrusted",
    MOTOR_JOINT: "flag (control uses the joint encoders)",
}


@dataclass(frozen=True)
class SensorFault:
    """One detected fault: which, when, how big, and the reaction taken."""

    fault: str            # "torso_encoder", "boom_pitch_encoder", "motor_joint_encoder:<joint>"
    cycle: int            # the sample on which it was declared
    t_s: float            # its time [s]
    first_cycle: int      # first sample of the persistence run that declared it
    value: float          # the fitted / measured disagreement [unit]
    unit: str
    threshold: float      # the tolerance it exceeded [unit]
    reaction: str
    detail: str

    def text(self) -> str:
        return (f"sensor fault {self.fault} at cycle {self.cycle} (t {self.t_s:.4f} s): {self.detail}; "
                f"reaction: {self.reaction}")

    def as_dict(self) -> dict:
        return asdict(self)


class _Persistence:
    """Consecutive samples beyond a tolerance: ``over`` counts one (the caller sets ``run = 0`` on a
    sample within it) and is true once, on the sample that makes ``need`` in a row."""

    __slots__ = ("need", "run", "first", "declared")

    def __init__(self, need: int) -> None:
        self.need, self.run, self.first, self.declared = need, 0, 0, False

    def over(self, cycle: int) -> bool:
        if not self.run:
            self.first = cycle
        self.run += 1
        if self.run >= self.need and not self.declared:
            self.declared = True
            return True
        return False


class TorsoBoomCheck:
    """Boom hip height vs kinematic hip height in single support: fits e = b + a delta (module doc, (a))."""

    def __init__(self, *, window_samples: int, tol_rad: float, tol_m: float, persistence: int,
                 min_spread_m: float) -> None:
        self.lam = 1.0 - 1.0 / float(window_samples)
        self.tol_rad = float(tol_rad)
        self.tol_m = float(tol_m)
        self.persistence = int(persistence)
        self.min_spread2 = float(min_spread_m) ** 2
        self.faults: List[SensorFault] = []
        self.active = ""                 # the first fault's name once declared ("" = healthy)
        self.delta = 0.0                 # latest fitted torso error [rad]
        self.offset = 0.0                # latest fitted boom height offset [m]
        self.fits = 0                    # samples on which the fit decided
        self.max_abs_delta = 0.0         # largest |delta| / |offset| fitted so far (nominal margins)
        self.max_abs_offset = 0.0
        self._w = self._sa = self._se = self._saa = self._sae = 0.0
        self._torso = _Persistence(self.persistence)
        self._boom = _Persistence(self.persistence)

    def update(self, cycle: int, t_s: float, e: float, a: float) -> Optional[SensorFault]:
        """One single-support sample: ``e`` = boom - kinematic hip height [m], ``a`` = hip x - stance foot x [m]."""
        lam = self.lam
        w = self._w = lam * self._w + 1.0
        sa = self._sa = lam * self._sa + a
        se = self._se = lam * self._se + e
        saa = self._saa = lam * self._saa + a * a
        sae = self._sae = lam * self._sae + a * e
        det = w * saa - sa * sa                      # w^2 var(a)
        if det <= w * w * self.min_spread2:
            return None
        delta = self.delta = (w * sae - sa * se) / det
        b = self.offset = (saa * se - sa * sae) / det
        self.fits += 1
        ad, ab = abs(delta), abs(b)
        if ad > self.max_abs_delta:
            self.max_abs_delta = ad
        if ab > self.max_abs_offset:
            self.max_abs_offset = ab
        found = None
        torso, boom = self._torso, self._boom
        if ad > self.tol_rad:
            if torso.over(cycle):
                found = self._declare(TORSO, cycle, t_s, torso.first, delta, "rad", self.tol_rad,
                                      f"torso encoder reads {delta:+.4f} rad off (boom vs kinematic hip height, fitted "
                                      f"over the stance sweep; boom offset {b:+.4f} m)")
        else:
            torso.run = 0
        if ab > self.tol_m and ad <= self.tol_rad:
            if boom.over(cycle):
                found = self._declare(BOOM, cycle, t_s, boom.first, b, "m", self.tol_m,
                                      f"boom hip height {b:+.4f} m off the kinematic one, independent of the stance "
                                      f"leg's angle (boom pitch encoder; fitted torso error {delta:+.4f} rad)")
        else:
            boom.run = 0
        return found

    def _declare(self, name, cycle, t_s, first, value, unit, thr, detail) -> SensorFault:
        f = SensorFault(fault=name, cycle=int(cycle), t_s=float(t_s), first_cycle=int(first), value=float(value),
                        unit=unit, threshold=float(thr), reaction=REACTIONS[name], detail=detail)
        self.faults.append(f)
        if not self.active:
            self.active = name
        return f


class MotorJointCheck:
    """Motor (aligned, through the gear) vs joint encoder per joint (module doc, (b))."""

    def __init__(self, *, tol_rad: float, persistence: int, motor_rad_per_count: float) -> None:
        self.tol_rad = float(tol_rad)
        self.persistence = int(persistence)
        self.motor_rad = float(motor_rad_per_count)
        self.faults: List[SensorFault] = []
        self.pending = False             # some joint is in a persistence run
        self.max_abs_residual = [0.0, 0.0, 0.0, 0.0]   # largest |r| seen per joint [rad] (updated on checks)
        self._runs = [_Persistence(self.persistence) for _ in JOINTS4]
        self._r_first = [0.0, 0.0, 0.0, 0.0]

    def update(self, cycle: int, t_s: float, r0: float, r1: float, r2: float, r3: float) -> Optional[SensorFault]:
        """Called by the driver only when some |r_i| > tol or a run is pending (cheap otherwise)."""
        found = None
        tol = self.tol_rad
        pending = False
        for i, r in enumerate((r0, r1, r2, r3)):
            ar = abs(r)
            if ar > self.max_abs_residual[i]:
                self.max_abs_residual[i] = ar
            run = self._runs[i]
            if ar > tol:
                if not run.run:
                    self._r_first[i] = r
                pending = pending or not run.declared
                if run.over(cycle):
                    found = self._declare(i, cycle, t_s, r)
            else:
                run.run = 0
        self.pending = pending
        return found

    def _declare(self, i: int, cycle: int, t_s: float, r: float) -> SensorFault:
        moved, n = abs(r - self._r_first[i]), self._runs[i].run
        counts = r / self.motor_rad
        if moved <= 2.0 * self.motor_rad:
            kind = (f"a step of {counts:+.1f} motor counts held over {n} samples "
                    f"(lost motor encoder counts, or a joint-encoder jump)")
        else:
            kind = (f"moving by {moved:.4f} rad over {n} samples "
                    f"(joint encoder stuck or slipping, or gear/belt slip)")
        f = SensorFault(fault=f"{MOTOR_JOINT}:{JOINTS4[i]}", cycle=int(cycle), t_s=float(t_s),
                        first_cycle=int(self._runs[i].first), value=float(r), unit="rad", threshold=self.tol_rad,
                        reaction=REACTIONS[MOTOR_JOINT],
                        detail=f"{JOINTS4[i]}: motor - joint encoder = {r:+.4f} rad, {kind}")
        self.faults.append(f)
        return f
