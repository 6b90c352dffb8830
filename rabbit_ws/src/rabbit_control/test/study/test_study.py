"""rabbit study: deterministic draws, resumable, serial == Dask LocalCluster (2 workers), report, rerun."""
import csv
import json

import pytest

from rabbit_control.study.cli import rerun_command
from rabbit_control.study.engine import run_study
from rabbit_control.study.spec import load_study, study_from_dict

SMALL = {"name": "ci_small", "seed": 42, "runs": 8, "steps": 5, "settle_steps": 2,
         "parameters": {"plant_torso_extra_mass_kg": {"uniform": [0.0, 6.0]},
                        "fault_bias_rad[0]": {"normal": [0.0, 0.004]},
                        "bounce_s": {"choice": [0.0, 0.005]}},
         "pushes": [{"step": 3, "s": {"grid": [0.3, 0.6]}, "force_n": {"grid": [-50.0, 50.0]}, "duration_s": 0.1}],
         "size": "plant_torso_extra_mass_kg"}


def _table(d):
    with open(d / "results.csv", newline="") as f:
        return list(csv.reader(f))


def test_draws_are_seeded_and_grids_cycle():
    s = study_from_dict(SMALL)
    assert s.draw(3) == s.draw(3) and s.draw(3) != s.draw(4)
    assert [s.draw(r)["push0_s"] for r in range(4)] == [0.3, 0.3, 0.6, 0.6]
    assert s.bridge_values(s.draw(0))["pushes"][0].startswith("3:0.3:-50")


def test_serial_equals_cluster_and_resumes(tmp_path):
    s = study_from_dict(SMALL)
    serial = run_study(s, tmp_path / "serial", serial=True, quiet=True)
    cluster = run_study(s, tmp_path / "cluster", workers=2, quiet=True)
    assert len(serial) == 8
    assert _table(tmp_path / "serial") == _table(tmp_path / "cluster")
    header = _table(tmp_path / "serial")[0]
    for col in ("run", "seed", "fell", "steps", "mean_speed_mps", "mean_step_length_m", "max_effort_nm",
                "efforts_saturated", "backward_steps", "rejected_touchdowns", "invalid_estimates",
                "p.plant_torso_extra_mass_kg", "p.push0_force_n", "p.fault_seed"):
        assert col in header
    # resumable: nothing is recomputed, a missing run is
    (tmp_path / "serial" / "runs" / "000005.json").unlink()
    seen = []
    again = run_study(s, tmp_path / "serial", serial=True, quiet=True, on_row=lambda r: seen.append(r["run"]))
    assert seen == [5] and _table(tmp_path / "serial") == _table(tmp_path / "cluster")
    assert [r["run"] for r in again] == list(range(8)) and cluster[5] == again[5]
    # a pushed run records the push as applied
    pert = json.loads(serial[0]["perturbations"])
    assert pert["pushes"] == ["3:0.3:-50:0.1"]
    # report and rerun
    from rabbit_control.study.report import make_report
    paths = make_report(tmp_path / "serial", tmp_path / "fig")
    assert all(p.exists() for p in paths)
    cmd = rerun_command(tmp_path / "serial", 2)
    assert cmd[:2] == ["rabbit", "walk"] and "sim_bridge.pushes=[\"3:0.6:-50:0.1\"]" in cmd


def test_shipped_studies_load():
    for name in ("masses_pm20", "torso_mass", "friction_unmodelled", "pushes", "compliant_ground",
                 "switch_bounce", "encoder_faults"):
        s = load_study(name)
        assert s.default_runs >= 4


def test_other_study_in_dir_refused(tmp_path):
    run_study(study_from_dict(dict(SMALL, runs=1)), tmp_path, serial=True, quiet=True)
    with pytest.raises(Exception):
        run_study(study_from_dict(dict(SMALL, runs=1, seed=1)), tmp_path, serial=True, quiet=True)
