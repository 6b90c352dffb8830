"""`rabbit report` on a recorded 30-step walk on the orbit: the figures answer their question, and
the report's numbers are `rabbit walk`'s (one definition: graph.monitor)."""
from __future__ import annotations

import json

import numpy as np
import pytest
from walking import walk

from rabbit_control.recording.reader import BagReader
from rabbit_control.report import truth
from rabbit_control.report.build import build_report
from rabbit_control.report.data import T_SIM_JOINTS, load_run
from rabbit_description.model import RabbitModel

pytestmark = [pytest.mark.graph, pytest.mark.slow]


@pytest.fixture(scope="module")
def orbit_walk(tmp_path_factory):
    """(walk summary, bag, report) of `rabbit walk --start orbit --steps 30 --record`."""
    import os

    from rabbit_control.graph.domain import allocate_domain_id
    from rabbit_runtime.network import local_graph_environment
    tmp = tmp_path_factory.mktemp("orbit30")
    bag = tmp / "orbit30.mcap"
    saved = dict(os.environ)
    with allocate_domain_id() as domain:   # module scope: the ros_domain fixture is per test
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        os.environ.update({k: v for k, v in local_graph_environment().items()
                           if k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE")})
        try:
            summary = walk(tmp, "orbit30", start="orbit", steps=30, record=str(bag))
        finally:
            os.environ.clear()
            os.environ.update(saved)
    assert not summary["fell"] and summary["steps"] >= 30, summary
    rep = build_report(bag, tmp / "report", gif=False)
    return summary, bag, rep


def test_report_prints_the_walks_speed_and_step_count(orbit_walk):
    summary, _, rep = orbit_walk
    s = json.loads((rep.out_dir / "summary.json").read_text())
    assert s["steps"] == summary["steps"]
    assert s["mean_speed_mps"] == pytest.approx(summary["mean_speed_mps"], rel=1e-12, abs=0)
    assert s["mean_step_length_m"] == pytest.approx(summary["mean_step_length_m"], rel=1e-12, abs=0)
    text = (rep.out_dir / "summary.txt").read_text()
    assert f"mean speed mps: {summary['mean_speed_mps']:.4g}" in text
    assert "latency" not in text                       # lockstep: no deadline statistics


def test_poincare_points_of_the_last_20_steps_lie_within_1_percent_of_their_fixed_point(orbit_walk):
    _, bag, rep = orbit_walk
    run = load_run(BagReader(bag))
    model = RabbitModel()
    sig, source = truth.sigma_minus(run, model)
    assert source.startswith("ground truth") and len(sig) >= 30
    last = sig[-21:]                                   # 20 map points (sigma_k, sigma_k+1)
    fixed = float(np.mean(last))                       # on the identity: sigma_k+1 = sigma_k
    assert np.all(np.abs(last[:-1] / fixed - 1) < 0.01) and np.all(np.abs(last[1:] / fixed - 1) < 0.01), last
    # the fixed point is the gait's orbit: within 5 % of the design's sigma- (PD walks it ~3 % fast)
    from rabbit_control.hzd.gait import library_gait_path, load_gait
    design = load_gait(library_gait_path("walk_0p75")).figures["sigma_minus"]
    assert fixed == pytest.approx(design, rel=0.05)
    # without the truth, the zero-dynamics estimate answers the same question to 2 %
    run.series[T_SIM_JOINTS] = None
    est, est_source = truth.sigma_minus(run, model)
    assert est_source.startswith("estimate") and len(est) == len(sig)
    assert np.all(np.abs(est / sig - 1) < 0.02), np.abs(est / sig - 1).max()
    assert {"limit_cycle", "poincare", "stick_strip"} <= set(rep.written)
