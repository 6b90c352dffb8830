"""Closed-loop Poincare map (hzd/closed_loop.py): under IOL its dominant eigenvalue is delta^2_zero."""
from rabbit_control.hzd.closed_loop import closed_loop_analysis
from rabbit_control.hzd.gait import library_gait_path, load_gait


def test_iol_dominant_eigenvalue_is_delta_zero_squared():
    gait = load_gait(library_gait_path("walk_0p75"))
    res = closed_loop_analysis(gait, "iol", settle_steps=10)
    d2 = gait.figures["delta_zero_sq"]
    assert abs(res.dominant_abs - d2) / d2 < 0.06, (res.dominant_abs, d2)
    ev = sorted(abs(e) for e in res.eigenvalues)
    assert ev[-2] < 0.5 * res.dominant_abs     # one slow eigenvalue, the transverse ones contract fast
    j = res.to_json()
    assert j["law"] == "iol" and len(j["eigenvalues_abs"]) == 10 and "fixed_point" in j
