"""`rabbit gait ...`: analyze re-computes the figures, design writes a verified file, plot writes PNGs."""
import json

import pytest
import yaml

from rabbit_control.cli import main
from rabbit_control.hzd.gait import library_gait_path, load_gait

REQUIRED = ("speed_mps", "step_length_m", "step_period_s", "delta_zero_sq", "exists", "stable", "peak_torque_nm",
            "min_normal_force_n", "max_friction_ratio", "cost_J")


def test_analyze_reports_the_reanalysed_figures_not_the_recorded_ones(tmp_path, capsys):
    doc = yaml.safe_load(library_gait_path("walk_0p75").read_text())
    doc["figures"]["speed_mps"] = 0.5        # a lie in the file
    doc["figures"]["cost_J"] = 1.0
    lying = tmp_path / "lying.yaml"
    lying.write_text(yaml.safe_dump(doc))
    out = tmp_path / "a.json"
    assert main(["gait", "analyze", str(lying), "--json", str(out)]) == 1
    report = json.loads(out.read_text())
    assert all(k in report for k in REQUIRED)
    assert report["speed_mps"] == pytest.approx(0.75, abs=1e-6)
    assert report["cost_J"] == pytest.approx(load_gait(library_gait_path("walk_0p75")).figures["cost_J"], rel=1e-9)
    assert not report["verified"] and any("speed_mps" in p for p in report["problems"])


def test_analyze_of_a_shipped_gait_is_clean(tmp_path):
    out = tmp_path / "a.json"
    assert main(["gait", "analyze", "walk_0p60", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["verified"] and report["design_violations"] == {} and report["stable"] is True


def test_design_writes_a_gait_that_loads_and_meets_the_asked_speed(tmp_path, rabbit):
    out = tmp_path / "w.yaml"
    assert main(["gait", "design", "--speed", "0.74", "--step-length", "0.39", "-o", str(out),
                 "--start", "walk_0p75", "--grid", "16", "--quiet"]) == 0
    gait = load_gait(out, model=rabbit)
    assert gait.name == "w"
    assert gait.figures["speed_mps"] == pytest.approx(0.74, abs=1e-5)


def test_design_with_an_impossible_speed_is_an_error_naming_the_speed(tmp_path, capsys):
    assert main(["gait", "design", "--speed", "9", "-o", str(tmp_path / "x.yaml"), "--quiet"]) == 2
    assert "speed 9.0 m/s" in capsys.readouterr().err
    assert not (tmp_path / "x.yaml").exists()


def test_plot_writes_every_figure(tmp_path):
    assert main(["gait", "plot", "walk_0p75", "-o", str(tmp_path)]) == 0
    names = {p.name for p in tmp_path.glob("*.png")}
    assert names == {"phase_portrait.png", "poincare_map.png", "energy.png", "virtual_constraints.png",
                     "torques.png", "contact.png", "stick_figure.png"}
    assert all((tmp_path / n).stat().st_size > 10_000 for n in names)
