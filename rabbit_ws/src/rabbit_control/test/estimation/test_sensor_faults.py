"""Sensor faults detected where the sensors are redundant (issue 13 item 2), on the offline loop
(rabbit_control.graph.offline) with the simulator's sensor fault models (rabbit_sim_bridge.io.faults):

- a torso-encoder bias (from the start, and as a step mid-walk) and a drift are named torso-encoder
  faults (boom vs kinematic hip height) within N samples, before any fall, and no estimate calls
  them "wrong stance leg?";
- a lost motor count is named by joint (motor vs joint encoder);
- a nominal 30-step walk with quantisation only, and with switch bounce, reports no fault, its
  largest disagreements well below the tolerances.
Run with -s to see the measured delays and margins."""
import math

import numpy as np
import pytest

from rabbit_control.graph.offline import OfflineRun
from rabbit_control.hzd.gait import library_gait_path, load_gait
from rabbit_control.supervision.faults import TorsoBoomCheck
from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.io.sensors import SensorConfig
from rabbit_sim_bridge.simulator import SimConfig

PARAMS = load_parameters()
GAIT = load_gait(library_gait_path("walk_0p75"), expected_fingerprint=PARAMS.fingerprint())
TORSO_N = 400          # samples: bound on the torso detection delay (measured ~230-310, see the prints)
MOTOR_N = 10           # samples: bound on the lost-count detection delay (persistence 5)


def _walk(steps=30, on_raw=None, **sensors):
    run = OfflineRun(GAIT, PARAMS, sim_config=SimConfig(sensors=SensorConfig(**sensors)))
    seen = {"reasons": [], "mj": 0.0}
    drive = run.driver.step

    def driver_step(*a, **k):
        d = drive(*a, **k)
        seen["mj"] = max(seen["mj"], float(np.max(np.abs(d.motor_position - d.position[3:]))))
        return d
    run.driver.step = driver_step
    if on_raw is not None:
        read = run.sim.read_sensors
        run.sim.read_sensors = lambda: on_raw(read())

    def on_cycle(k, est, ph, out):
        if est.reason:
            seen["reasons"].append((k, est.reason))
    summary = run.run(steps=steps, max_time_s=steps * 0.7 + 2.0, on_cycle=on_cycle)
    return run, summary, seen


@pytest.mark.parametrize("sensors", [{}, {"bounce_s": 0.004}], ids=["quantisation", "switch_bounce"])
def test_no_fault_on_a_nominal_30_step_walk(sensors):
    run, summary, seen = _walk(**sensors)
    assert summary["steps"] >= 30 and not summary["fell"]
    assert summary["sensor_faults"] == []
    ch, ec, dc = run.estimator.sensor_check, run.estimator.config, run.driver.config
    print(f"\nnominal ({sensors or 'quantisation only'}): fitted |torso error| max {ch.max_abs_delta * 1e3:.2f} mrad "
          f"(tolerance {ec.torso_fault_tolerance_rad * 1e3:.0f}), |boom offset| max {ch.max_abs_offset * 1e3:.2f} mm "
          f"(tolerance {ec.boom_fault_tolerance_m * 1e3:.0f}), |motor - joint| max {seen['mj'] * 1e3:.2f} mrad "
          f"(tolerance {dc.encoder_fault_tolerance_rad * 1e3:.0f}); {ch.fits} fits")
    assert ch.fits > 5000
    assert ch.max_abs_delta < ec.torso_fault_tolerance_rad / 4
    assert ch.max_abs_offset < ec.boom_fault_tolerance_m / 4
    assert seen["mj"] < dc.encoder_fault_tolerance_rad / 2


def _torso(summary):
    faults = summary["sensor_faults"]
    assert faults, "no sensor fault detected"
    assert faults[0]["fault"] == "torso_encoder", faults
    assert all(f["fault"] != "boom_pitch_encoder" and not f["fault"].startswith("motor") for f in faults), faults
    return faults[0]


def _no_wrong_stance_after(seen, cycle):
    late = [r for k, r in seen["reasons"] if k >= cycle and "wrong stance leg" in r]
    assert not late, late[:3]


@pytest.mark.parametrize("bias", [0.03, -0.02])
def test_a_torso_bias_from_the_start_is_named_a_torso_encoder_fault(bias):
    run, summary, seen = _walk(steps=12, fault_bias_rad=(bias, 0.0, 0.0, 0.0, 0.0))
    f = _torso(summary)
    assert math.copysign(1.0, f["value"]) == math.copysign(1.0, bias) and abs(f["value"] - bias) < 0.3 * abs(bias)
    assert f["delay_cycles"] is not None and 0 <= f["delay_cycles"] <= TORSO_N
    print(f"\ntorso bias {bias:+.3f} rad from t = 0: {f['fault']} at cycle {f['cycle']} (t {f['t_s']:.3f} s), "
          f"N = {f['delay_cycles']} samples after the first single-support sample ({f['delay_s']:.3f} s)")
    _no_wrong_stance_after(seen, f["cycle"])


def test_a_torso_bias_step_mid_walk_is_named_within_n_samples():
    res_t = 2 * math.pi / PARAMS.torso_encoder_counts_per_rev
    step_cycle, counts = 3000, int(round(0.025 / res_t))

    def biased(r):
        if r.cycle >= step_cycle:
            import dataclasses
            return dataclasses.replace(r, torso_counts=r.torso_counts + counts)
        return r
    run, summary, seen = _walk(steps=16, on_raw=biased)
    f = _torso(summary)
    n = f["cycle"] - step_cycle
    assert f["first_cycle"] >= step_cycle and 0 < n <= TORSO_N
    assert not summary["fell"]
    print(f"\ntorso bias step of {counts * res_t:+.4f} rad ({counts} counts) at cycle {step_cycle}: {f['fault']} "
          f"at cycle {f['cycle']}: N = {n} samples ({n * 1.5:.0f} ms); fitted {f['value']:+.4f} rad")
    _no_wrong_stance_after(seen, f["cycle"])


@pytest.mark.parametrize("rate", [0.02, -0.02, 0.005])
def test_a_torso_drift_is_named_before_the_walk_fails(rate):
    run, summary, seen = _walk(steps=30, fault_drift_rad_s=(rate, 0.0, 0.0, 0.0, 0.0))
    f = _torso(summary)
    assert 0 < f["delay_cycles"] <= TORSO_N
    end = len(run.commands)          # the last cycle run (a fall ends the run)
    print(f"\ntorso drift {rate:+.3f} rad/s: error reaches the tolerance at {f['injected_at_s']:.3f} s; {f['fault']} "
          f"at cycle {f['cycle']} (t {f['t_s']:.3f} s): N = {f['delay_cycles']} samples ({f['delay_s']:.3f} s); "
          f"walk: {summary['steps']} steps, fell {summary['fell']} {summary.get('fall_reason') or ''}")
    if summary["fell"]:
        print(f"  fall at cycle {end}: detected {end - f['cycle']} samples ({(end - f['cycle']) * 1.5e-3:.2f} s) before")
        assert end - f["cycle"] > 667      # at least 1 s before the fall
    _no_wrong_stance_after(seen, f["cycle"])


def test_a_lost_motor_count_is_named_by_joint():
    run, summary, seen = _walk(steps=8, fault_lost_count_joint="left_knee", fault_lost_counts=10,
                               fault_lost_count_at_s=1.5)
    faults = summary["sensor_faults"]
    assert [f["fault"] for f in faults] == ["motor_joint_encoder:left_knee"], faults
    f = faults[0]
    assert 0 <= f["delay_cycles"] <= MOTOR_N
    print(f"\nlost 10 motor counts on left_knee at 1.5 s: {f['fault']} at cycle {f['cycle']}: "
          f"N = {f['delay_cycles']} samples; {f['detail']}")


def test_the_fit_separates_a_torso_error_from_a_boom_offset():
    rng = np.random.default_rng(1)
    for delta, b, name in ((0.02, 0.0, "torso_encoder"), (0.0, 0.008, "boom_pitch_encoder"), (0.0, 0.0, None)):
        ch = TorsoBoomCheck(window_samples=200, tol_rad=0.01, tol_m=0.005, persistence=10, min_spread_m=0.03)
        for k in range(2000):
            a = 0.2 - 0.4 * ((k % 350) / 350.0)          # hip x - foot x sweeps every step
            ch.update(k, k * 0.0015, b + a * delta + rng.normal(0, 0.0003), a)
        assert [f.fault for f in ch.faults] == ([name] if name else []), (name, ch.faults)
        assert abs(ch.delta - delta) < 2e-3 and abs(ch.offset - b) < 1e-3
