"""`rabbit report`: every figure and the summary from a short synthetic walk."""
import json
import math

import numpy as np
import pytest
from PIL import Image

from rabbit_control.cli import main
from rabbit_control.recording.reader import BagReader
from rabbit_control.report.build import build_report
from rabbit_control.report.data import load_run
from rabbit_control.report.figures import sigma_before_impacts
from rabbit_control.report.summary import summarise


FIGURES = ("joint_tracking", "joint_angles", "torques", "limit_cycle", "poincare", "ground_forces",
           "stick_strip", "walk_gif")


@pytest.fixture(scope="module")
def report(synthetic_bag, tmp_path_factory):
    path, _ = synthetic_bag
    return build_report(path, tmp_path_factory.mktemp("out"), gif_frames=8)


def test_every_figure_is_written_as_a_readable_image(report):
    assert report.skipped == {}
    for name in FIGURES:
        with Image.open(report.written[name]) as im:
            assert im.size[0] >= 300 and im.size[1] >= 150, name
    with Image.open(report.written["walk_gif"]) as gif:
        assert gif.n_frames == 8


def test_summary_recovers_the_walk_it_was_made_of(report, synth):
    LEG_M, PERIOD_S, STEP_S, THETA_MINUS = synth.LEG_M, synth.PERIOD_S, synth.STEP_S, synth.THETA_MINUS
    s = json.loads(report.written["summary.json"].read_text())
    steps_per = round(STEP_S / PERIOD_S)
    assert s["steps"] == (2000 - 1) // steps_per
    step_length = 2 * LEG_M * math.sin(THETA_MINUS)            # one foot placed ahead of the other
    # rabbit walk's definitions (graph.monitor.walk_figures): hip advance between pre-impact samples over
    # the time between impacts -- exactly one foot advance per step here; the step length is the feet's
    # distance on the pre-impact sample through the robot's model (the made-up legs only roughly fit it)
    assert s["mean_speed_mps"] == pytest.approx(step_length / (steps_per * PERIOD_S), rel=1e-9)
    assert s["mean_step_length_m"] == pytest.approx(step_length, rel=0.2)
    assert s["walk_figures_source"].startswith("ground truth")
    assert s["peak_commanded_torque_Nm"]["left hip"] == pytest.approx(30.0, rel=1e-3)
    assert s["bridge_status"]["mode"] == "lockstep"
    # a lockstep run has no deadlines: no latency percentiles, no late commands in its summary
    assert not {"latency_p50_ms", "latency_p99_ms", "latency_max_ms", "commands_late"} & set(s["bridge_status"])
    assert "latency" not in report.written["summary.txt"].read_text()
    assert s["gait"] == "synthetic"
    assert "steps: 6" in report.written["summary.txt"].read_text()


def test_energy_per_metre_is_the_actuators_absolute_work_over_distance(report, synth):
    # independent sum over the generated messages: |tau . qdot| dt, tau applied, qdot true rates
    tau, qdot, x = {}, {}, []
    for topic, msg, k in synth.synthetic_walk(2000):
        if topic == "/rabbit/sim/plant":
            tau[k] = np.array(msg.applied_effort)
        elif topic == "/rabbit/sim/joint_states":
            qdot[k] = np.array(msg.velocity[3:7])
            x.append(msg.position[0])
    work = sum(float(np.abs(tau[k] * qdot[k]).sum()) for k in tau) * synth.PERIOD_S
    s = report.summary
    assert s["energy"]["actuator_work_J"] == pytest.approx(work, rel=1e-9)
    assert s["energy"]["energy_per_metre_J_per_m"] == pytest.approx(work / (x[-1] - x[0]), rel=1e-9)
    m, g = s["robot_mass_kg"], 9.81
    assert s["energy"]["specific_cost_of_transport"] == pytest.approx(work / (m * g * (x[-1] - x[0])), rel=1e-3)


def test_poincare_section_takes_sigma_on_the_sample_before_each_impact(synthetic_bag):
    run = load_run(BagReader(synthetic_bag[0]))
    sig = sigma_before_impacts(run)
    # the generator's sigma on the last sample of step j is 45 + 5 * 0.6**j + 3 * (1 - 1/333)
    expected = [45.0 + 5.0 * 0.6 ** j + 3.0 * (332 / 333) for j in range(6)]
    assert sig == pytest.approx(expected, rel=1e-12)


def test_figures_without_their_topics_are_skipped_and_listed(tmp_path, synth):
    TOPICS = synth.TOPICS
    path = tmp_path / "partial.mcap"
    keep = {"/rabbit/hw/command", "/rabbit/phase"}
    from rabbit_control.recording.writer import BagWriter
    from rclpy.serialization import serialize_message
    with BagWriter(path) as w:
        for t in keep:
            w.add_topic(t, TOPICS[t])
        for topic, msg, k in synth.synthetic_walk(700):
            if topic in keep:
                w.write(topic, serialize_message(msg), k, k)
    rep = build_report(path, tmp_path / "out", gif=False)
    assert set(rep.written) == {"torques", "summary.json", "summary.txt"}
    assert "/rabbit/hzd/status" in rep.skipped["joint_tracking"]
    assert rep.summary["steps"] == 2 and "energy_per_metre_J_per_m" not in rep.summary["energy"]


def test_cli_reports_a_truncated_recording_with_recover(tmp_path, capsys, synth):
    path = tmp_path / "cut.mcap"
    synth.record(path, 1400, flush_period_s=0.2)  # several chunks, cut inside the last ones
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * 0.8)])
    assert main(["report", str(path), "-o", str(tmp_path / "r"), "--no-gif"]) == 2
    assert "truncated" in capsys.readouterr().err
    assert main(["report", str(path), "-o", str(tmp_path / "r"), "--no-gif", "--recover"]) == 0
    out = capsys.readouterr().out
    assert "damaged recording" in out and (tmp_path / "r" / "torques.png").is_file()
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["damage"]


def _record_in_order(path, synth, n_cycles, order):
    """The synthetic walk with two cycles per log time (a recorder on a coarse clock), each
    topic's equal-log-time messages written in the order ``order(group)`` gives."""
    from rclpy.serialization import serialize_message
    from rabbit_control.recording.writer import BagWriter
    groups = {}
    for topic, msg, k in synth.synthetic_walk(n_cycles):
        groups.setdefault((k // 2, topic), []).append((serialize_message(msg), k))
    with BagWriter(path) as w:
        for name, type_name in synth.TOPICS.items():
            w.add_topic(name, type_name)
        for (g, topic), items in groups.items():
            log_ns = 2 * g * 1_500_000 + 1000
            for data, k in order(items):
                w.write(topic, data, log_ns, k * 1_500_000)


def test_the_summary_does_not_depend_on_the_file_order_of_equal_log_time_messages(tmp_path, synth):
    import random
    rng = random.Random(7)
    orders = {"as generated": lambda items: items, "reversed": lambda items: items[::-1],
              "shuffled": lambda items: rng.sample(items, len(items))}
    summaries = {}
    for name, order in orders.items():
        path = tmp_path / f"{name.replace(' ', '_')}.mcap"
        _record_in_order(path, synth, 1400, order)
        s = summarise(load_run(BagReader(path)), mass_kg=synth.MASS_KG, g_mps2=synth.G)
        s.pop("recording")
        summaries[name] = s
    assert [m.publish_time_ns for m in BagReader(tmp_path / "reversed.mcap").messages(["/rabbit/phase"])][:2] == \
        [1_500_000, 0]  # the file really holds them out of order
    assert summaries["reversed"] == summaries["as generated"] == summaries["shuffled"]
    steps_per = round(synth.STEP_S / synth.PERIOD_S)
    s = summaries["reversed"]
    assert s["steps"] == (1400 - 1) // steps_per and s["sigma_minus_kgm2_per_s"]["count"] == s["steps"]


def test_a_report_topic_of_another_type_is_skipped_with_a_warning_naming_topic_and_type(tmp_path, synth, capsys):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    from rabbit_control.recording.reader import UnknownTypeWarning
    from rabbit_control.recording.schema import MessageDefinition
    from rabbit_control.recording.writer import BagWriter
    path = tmp_path / "odd.mcap"
    with BagWriter(path) as w:
        w.add_topic("/rabbit/phase", synth.TOPICS["/rabbit/phase"])
        w.add_topic("/rabbit/state", "std_msgs/msg/String")
        w.add_topic("/rabbit/hzd/status", "rabbit_msgs/msg/HzdStatus", definition=MessageDefinition(
            "rabbit_msgs/msg/HzdStatus", "ros2idl", "module rabbit_msgs { };"), topic_type_hash="")
        for topic, msg, k in synth.synthetic_walk(700):
            if topic == "/rabbit/phase":
                w.write(topic, serialize_message(msg), k, k)
                w.write("/rabbit/state", serialize_message(String(data="?")), k, k)
                w.write("/rabbit/hzd/status", b"\x00\x01\x00\x00", k, k)
    with pytest.warns(UnknownTypeWarning) as caught:
        rep = build_report(path, tmp_path / "out", gif=False)
    texts = [str(w.message) for w in caught]
    assert any("topic /rabbit/state of type std_msgs/msg/String is skipped" in t for t in texts)
    assert any("topic /rabbit/hzd/status of type rabbit_msgs/msg/HzdStatus is skipped" in t and "ros2idl" in t
               for t in texts)
    assert "/rabbit/state was recorded but skipped" in rep.skipped["limit_cycle"]
    assert set(rep.summary["skipped_topics"]) == {"/rabbit/state", "/rabbit/hzd/status"}
    assert rep.summary["steps"] == 2
    assert main(["report", str(path), "-o", str(tmp_path / "cli"), "--no-gif"]) == 0
    err = capsys.readouterr().err
    assert "rabbit: warning:" in err and "/rabbit/state of type std_msgs/msg/String" in err
    assert "/rabbit/hzd/status of type rabbit_msgs/msg/HzdStatus" in err


def test_recovery_reports_from_the_chunks_after_a_damaged_one_too(tmp_path, capsys, synth):
    import io
    from mcap.reader import make_reader
    path = tmp_path / "hit.mcap"
    synth.record(path, 1400, flush_period_s=0.2)
    raw = bytearray(path.read_bytes())
    chunks = sorted(make_reader(io.BytesIO(bytes(raw))).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    hit = chunks[len(chunks) // 3]
    at = hit.chunk_start_offset + hit.chunk_length // 2
    raw[at:at + 64] = bytes(64)
    path.write_bytes(bytes(raw))
    assert main(["report", str(path), "-o", str(tmp_path / "r"), "--no-gif", "--recover"]) == 0
    out = capsys.readouterr().out
    assert f"lost chunk at byte {hit.chunk_start_offset}: log time" in out and "cycles" in out
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["steps"] == (1400 - 1) // round(synth.STEP_S / synth.PERIOD_S)  # the steps after the damage count
    assert s["damage"] and f"at byte {hit.chunk_start_offset}" in s["damage"][0]
