"""Closed-loop Poincare map (hzd/closed_loop.py): under IOL its dominant eigenvalue is delta^2_zero.

IOL zeroes the outputs fast (20 rad/s), so the full-order map of plant + controller + 1.5 ms sampling
has one slow eigenvalue, the hybrid zero dynamics' delta^2_zero, and the rest near 0. Measured on
walk_0p75 with the full defaults (3 bases, amplitudes 1, 2, 3 h): 0.647 +- 0.010 against delta^2_zero
0.633 (+2.2 %); the fit at amplitude 1 h alone gives 0.632, at 3 h 0.649 (the map's curvature), and the
walk's own transient (DMD, no derivatives) 0.640 +- 0.016. Hence 4 % (about 3 sd, or the amplitude
dependence and the output dynamics' finite speed together). The test runs a cheaper set-up (2 bases,
4-step transients) to stay under a minute.
"""
import numpy as np

from rabbit_control.hzd.closed_loop import closed_loop_analysis
from rabbit_control.hzd.gait import library_gait_path, load_gait


def test_iol_dominant_eigenvalue_is_delta_zero_squared():
    gait = load_gait(library_gait_path("walk_0p75"))
    res = closed_loop_analysis(gait, "iol", bases=2, transient_steps=4, bootstrap=100)
    d2 = gait.figures["delta_zero_sq"]
    assert abs(res.dominant_abs - d2) / d2 < 0.04, (res.dominant_abs, d2, res.dominant_sd)
    assert res.dominant_sd < 0.03, res.dominant_sd                       # pinned down, not a precise-looking guess
    assert abs(np.imag(res.eigenvalues[0])) < 1e-9 and np.real(res.eigenvalues[0]) > 0   # a real, monotone mode
    ev = sorted(abs(e) for e in res.eigenvalues)
    assert ev[-2] < 0.5 * res.dominant_abs     # one slow eigenvalue, the transverse ones contract fast
    # the fixed point: converged below the tolerance (1 h); every base's own return within it
    assert res.converged and res.residual < 1.0, (res.settle_moved, res.residual)
    # the map is smooth enough under IOL: what no smooth fit explains is a fraction of the perturbation
    assert res.fit_residual < 0.25 and res.failed == 0, (res.fit_residual, res.failed)
    # the walk's own transient (no derivatives) agrees within the two uncertainties
    assert res.transient_agrees, (res.transient_abs, res.transient_sd, res.dominant_abs, res.dominant_sd)
    assert abs(res.transient_abs - d2) / d2 < 0.06, (res.transient_abs, d2)
    j = res.to_json()
    assert j["law"] == "iol" and len(j["eigenvalues_abs"]) == 10 and "fixed_point" in j
    assert j["reliable"] and j["problems"] == [] and j["dominant_abs"] == res.dominant_abs
    assert {"dominant_abs_sd", "jacobian_fit", "transient"} <= set(j)


def _result(dominant_sd_base, transient, converged=True):
    from rabbit_control.hzd.closed_loop import ClosedLoopResult
    ev = np.array([-0.86, 0.5, 0.1] + [0.0] * 7, dtype=complex)
    return ClosedLoopResult("pd", False, ev, np.zeros(10), 0.3, 0.1, 9, eigenvalues_sd=np.zeros(10),
                            dominant_bootstrap_sd=0.01, dominant_by_base=np.array([0.82, 0.88, 0.89]),
                            dominant_base_sd=dominant_sd_base, dominant_by_amplitude=np.array([0.86, 0.86]),
                            fit_residual=0.9, fit_scale=0.7, converged=converged, settle_moved=0.4,
                            transient_abs=transient, transient_sd=0.05, transient_eigenvalues=np.array([transient]))


def test_an_uncertain_or_contradicted_figure_is_flagged_not_printed_as_known():
    from rabbit_control.hzd.cli import closed_loop_line
    ok = _result(0.02, 0.88)
    assert ok.problems() == [] and "UNRELIABLE" not in closed_loop_line(ok.to_json())
    assert "0.860 +- 0.020" in closed_loop_line(ok.to_json())      # max(bootstrap, bases), amplitudes agree
    wide = _result(0.2, 0.88)                  # the bases disagree: sd 0.2 > 0.05
    assert len(wide.problems()) == 1 and "UNRELIABLE: dominant |lambda| uncertain" in closed_loop_line(wide.to_json())
    contra = _result(0.02, 0.5)                # the walk's own transient says otherwise
    assert "transient" in contra.problems()[0] and not contra.to_json()["reliable"]
    assert "not converged" in _result(0.02, 0.88, converged=False).problems()[0]
