"""One configuration path (issue 10): `rabbit walk --set NODE.PARAM=VALUE` reaches the node that
declares it, changes what it should, is recorded, and `--verify` re-produces the run with it."""
import subprocess
import sys

import pytest

from walking import walk

pytestmark = [pytest.mark.graph]


def test_a_plant_parameter_set_on_the_bridge_changes_the_walk(tmp_path, ros_domain):
    nominal = walk(tmp_path, "nominal", steps=6, start="orbit", settle_steps=2)
    loaded = walk(tmp_path, "loaded", steps=6, start="orbit", settle_steps=2,
                  sets=["sim_bridge.plant_torso_extra_mass_kg=10"])
    assert not nominal["fell"] and not loaded["fell"]
    params = (tmp_path / "logs-loaded" / "params.yaml").read_text()
    assert "plant_torso_extra_mass_kg: 10.0" in params
    print(f"speed nominal {nominal['mean_speed_mps']:.4f} m/s, +10 kg on the torso {loaded['mean_speed_mps']:.4f} m/s")
    assert abs(loaded["mean_speed_mps"] - nominal["mean_speed_mps"]) > 1e-3, "10 kg on the plant's torso changes the gait"
    assert loaded["impact_cycles"] != nominal["impact_cycles"]


def test_a_controller_parameter_set_is_the_one_the_node_used_recorded_and_verified(tmp_path, ros_domain):
    from rabbit_control.recording.plan import recorded_node_parameters
    from rabbit_control.recording.reader import BagReader
    bag = tmp_path / "kd.mcap"
    s = walk(tmp_path, "kd", steps=3, start="orbit", record=str(bag), sets=["hzd_controller.pd_kd_hip_nms_rad=12"])
    assert not s["fell"]
    assert recorded_node_parameters(BagReader(bag))["hzd_controller"]["pd_kd_hip_nms_rad"] == 12.0
    out = subprocess.run([sys.executable, "-m", "rabbit_control.cli", "replay", str(bag), "--verify"],
                         capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert out.returncode == 0 and "every output message re-produced identically" in out.stdout, out.stdout + out.stderr


@pytest.mark.parametrize("item, words", [
    ("hzd_controller.no_such_param=1", ["no_such_param", "hzd_controller"]),
    ("no_such_node.gain=1", ["unknown node 'no_such_node'"]),
    ("hzd_controller.pd_kd_hip_nms_rad=fast", ["pd_kd_hip_nms_rad", "float"]),
    ("sim_bridge.plant_torso_extra_mass_kg=1000", ["plant_torso_extra_mass_kg", "outside its valid range"]),
])
def test_a_bad_set_stops_the_walk_within_seconds_with_one_line(tmp_path, item, words):
    import time
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, "-m", "rabbit_control.cli", "walk", "--set", item, "--log-dir",
                          str(tmp_path / "logs")], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and all(w in lines[0] for w in words), out.stderr
    assert time.monotonic() - t0 < 30
    assert not (tmp_path / "logs" / "sim_bridge.log").exists(), "refused before any process started"


def test_a_misspelled_ros_args_parameter_stops_the_node(tmp_path):
    from rabbit_control.graph.processes import resolve_executable
    for pkg, exe in (("rabbit_control", "hzd_controller"), ("rabbit_sim_bridge", "sim_bridge"),
                     ("rabbit_control", "control_container")):
        out = subprocess.run([resolve_executable(pkg, exe), "--ros-args", "-p", "no_such_param:=1"],
                             capture_output=True, text=True, timeout=60)
        assert out.returncode == 2 and "no_such_param" in out.stderr, (exe, out.stderr)
