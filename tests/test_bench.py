"""`rabbit bench --quick` end to end: every figure of the JSON is there, finite, and consistent.

No timing thresholds here (the figures are the benchmark's, docs/PERFORMANCE.md): what is
checked is that each measurement ran and produced a number that means something.
"""
import json
import math
import subprocess
import sys

import pytest

from rabbit_runtime.bus import LocalBus

ARRANGEMENTS = ("processes", "composed")
NODES = ("encoder_driver", "estimator", "leg_commutation", "hzd_controller")


def _positive(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    path = out / "bench.json"
    proc = subprocess.run([sys.executable, "-m", "rabbit_control.cli", "bench", "--quick", "--json", str(path),
                           "--out-dir", str(out / "runs")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(path.read_text()), proc.stdout, proc.stderr


@pytest.mark.graph
def test_every_figure_is_written_and_finite(bench):
    r, _, _ = bench
    for arr in ARRANGEMENTS:
        assert _positive(r["transport_baseline"][arr]["cycles_per_s"]), arr
        assert _positive(r["lockstep"][arr]["cycles_per_s"]), arr
        rt = r["realtime"][arr]
        assert isinstance(rt["cycles"], int) and rt["cycles"] > 0, arr
        # a tick either advances the plant or was skipped; an on-time command integrates its period on arrival,
        # before that period's tick, so a run that ended in between has one cycle more than ticks (it showed
        # once the status stopped skipping six ticks in every walk, e0e4236)
        assert rt["ticks"] >= rt["cycles"] - 1, (arr, rt["ticks"], rt["cycles"])
        assert 0.0 <= rt["deadline_miss_ratio"] <= 1.0, arr
        for k in ("latency_p50_ms", "latency_p99_ms", "latency_max_ms"):
            assert _positive(rt[k]), (arr, k)
        assert rt["latency_p50_ms"] <= rt["latency_p99_ms"] <= rt["latency_max_ms"], arr
        assert rt["latency_samples"] > 0
    for node in NODES:
        v = r["node_compute_us"][node]
        assert _positive(v["p50"]) and _positive(v["p99"]) and v["p50"] <= v["p99"], node
    assert _positive(r["plant_step_us"]["p50"]) and r["plant_step_us"]["p50"] <= r["plant_step_us"]["p99"]


@pytest.mark.graph
def test_recorder_cost_and_runs_that_walked(bench):
    r, out, _ = bench
    rec = r["recorder"]
    assert _positive(rec["lockstep_cycles_per_s"]["with"]) and _positive(rec["lockstep_cycles_per_s"]["without"])
    assert r["lockstep"]["composed_recording"]["cycles"] > 0
    assert r["realtime"]["composed_recording"]["cycles"] > 0
    # the lockstep runs really ran the graph: the bridge counted the cycles the bench waited for
    assert r["lockstep"]["composed"]["cycles"] >= r["settings"]["lockstep_cycles"] // 2
    # the offline reference walked on the orbit (the same cores the graph runs)
    assert r["offline_reference"]["steps"] >= 1 and not r["offline_reference"]["fell"]
    # every process of a lockstep run used CPU
    assert all(v > 0 for v in r["lockstep"]["composed"]["cpu_us_per_cycle"].values())
    # the table printed the figures it wrote
    assert f"{r['lockstep']['composed']['cycles_per_s']:.0f}" in out
    assert "transport limit" in out


@pytest.mark.graph
def test_each_realtime_walk_against_its_floor_measured_right_before(bench):
    """The real-time floor of each arrangement's shape ran for as long as the walk, at the walk's
    priorities, and the walk's misses are set against it (no timing threshold: only the accounting)."""
    r, out, _ = bench
    secs = r["settings"]["realtime_s"]
    prio = r["settings"]["realtime_runs_priorities"]
    # the recording walk's recorder: SCHED_FIFO 1 (below every control process) when priorities apply
    assert r["settings"]["realtime_recording_walk_recorder_priority"] == (1 if prio else 0)
    for arr, shape in (("composed", 2), ("processes", 5), ("composed_recording", 2)):
        rt = r["realtime"][arr]
        fl = rt["floor"]
        assert fl["processes"] == shape and fl["seconds"] == secs, arr
        assert abs(fl["ticks"] - secs / 0.0015) <= 3, (arr, fl["ticks"])
        assert isinstance(fl["misses"], int) and 0 <= fl["ticks_skipped"] <= fl["misses"] <= fl["ticks"], arr
        assert 0.0 <= fl["deadline_miss_ratio"] <= 1.0, arr
        assert fl["deadline_miss_ratio"] == pytest.approx(fl["misses"] / fl["ticks"]), arr
        assert 0 < fl["latency_samples"] <= fl["ticks"], arr
        for k in ("latency_p50_ms", "latency_p99_ms", "latency_max_ms"):
            assert _positive(fl[k]), (arr, k)
        assert fl["latency_p50_ms"] <= fl["latency_p99_ms"] <= fl["latency_max_ms"], arr
        # the walk's scheduling: the head at the bridge's priority, each relay at its node's
        assert list(fl["priorities"]) == ["bridge (head)", *NODES[:shape - 1]], arr
        assert fl["priorities"]["bridge (head)"] == prio.get("sim_bridge", {}).get("realtime_priority", 0), arr
        for node in NODES[:shape - 1]:
            assert fl["priorities"][node] == prio.get(node, {}).get("realtime_priority", 0), (arr, node)
        assert len(fl["tuning"]) == shape, (arr, fl["tuning"])   # every process said how it was tuned
        if prio:
            assert all("SCHED_FIFO" in line for line in fl["tuning"].values()), (arr, fl["tuning"])
        # the goal: at most twice the floor's misses; a floor of no misses gives no ratio, and no "met"
        if fl["misses"] == 0:
            assert rt["miss_ratio_to_floor"] is None and rt["floor_goal"].startswith("undefined"), arr
            assert rt["floor_goal_met"] is False, arr
        else:
            ratio = rt["miss_ratio_to_floor"]
            assert ratio == pytest.approx(rt["deadline_miss_ratio"] / fl["deadline_miss_ratio"]), arr
            assert rt["floor_goal"] == ("met" if ratio <= 2.0 else "not met") and rt["floor_goal_met"] == (ratio <= 2.0)
        assert f"{fl['deadline_miss_ratio'] * 100:.2f} % ({fl['misses']} of {fl['ticks']})" in out, arr
        assert rt["floor_goal"] in out, arr


# the processes each real-time walk starts (rabbit_control.graph.bringup.start_graph) and its monitor
WALK_PROCESSES = {"processes": {"sim_bridge", *NODES}, "composed": {"sim_bridge", "control_container"},
                  "composed_recording": {"sim_bridge", "control_container", "recorder"}}
MONITOR = "monitor (this process)"
PERIOD_S = 0.0015


@pytest.mark.graph
def test_each_realtime_walk_reports_the_cpu_per_cycle_of_every_process_it_started(bench):
    """CPU per cycle of the bridge, each control process (and the recorder) and the walk monitor, over the
    walking window: each did work in it, and together they used no more than the machine's CPUs could
    give in the window's wall time, nor (the bridge paces at 667 Hz) much more than CPUs x 1.5 ms a cycle."""
    r, out, _ = bench
    cpus = r["machine"]["cpus"]
    table = out.splitlines()
    for name, procs in WALK_PROCESSES.items():
        rt = r["realtime"][name]
        cpu, cycles, wall_s = rt["cpu_us_per_cycle"], rt["cpu_window_cycles"], rt["cpu_window_s"]
        recording = name.endswith("_recording")
        section = next(i for i, ln in enumerate(table)
                       if ln.startswith("| realtime while recording" if recording else "| realtime "))
        label = "|   CPU per cycle [us] " if recording else f"|   CPU per cycle [us], {name} "
        row = next(ln for ln in table[section:] if ln.startswith(label))
        if rt["walk"]["fell"] is not False and cycles == 0:
            # a real-time walk that fell (or failed) within its warm-up: no window, no figure
            assert cpu == {} and wall_s == 0.0 and "| - " in row, (name, rt["walk"], row)
            continue
        assert set(cpu) == {*procs, MONITOR}, (name, cpu)
        assert all(_positive(v) for v in cpu.values()), (name, cpu)
        # a window of the walk: past the warm-up, within the cycles the bridge ticked
        assert 0 < cycles < rt["cycles"] and _positive(wall_s), (name, cycles, rt["cycles"])
        total_s = sum(cpu.values()) * 1e-6 * cycles
        assert total_s <= cpus * wall_s * 1.05 + 0.02, (name, cpu, cycles, wall_s)
        # the window's wall time per cycle is the tick's, or more when the bridge skipped ticks
        slack = 1.0 + rt["ticks_skipped"] / max(1, rt["cycles"]) + 0.25
        assert sum(cpu.values()) <= cpus * PERIOD_S * 1e6 * slack, (name, cpu, rt["ticks_skipped"])
        # the table printed them, under the walk (the lockstep section has rows of the same name)
        for k, v in cpu.items():
            assert f"{k.split(' ')[0]} {v:.0f}" in row, (name, k, row)
        assert f"(total {sum(cpu.values()):.0f})" in row, (name, row)
        floor_cpu = rt["floor"].get("cpu_us_per_cycle")   # the floor's, where the floor measures it
        if floor_cpu:
            row = table[table.index(row) + 1]
            assert row.startswith("|   ... its real-time floor's"), (name, row)
            assert all(f"{k.split(' ')[0]} {v:.0f}" in row for k, v in floor_cpu.items()), (name, row)


def test_the_walks_cpu_window_runs_from_past_the_warm_up_to_the_decision(tmp_path):
    """bringup.CpuWindow over a busy child process: its CPU over the window's cycles; a monitor that saw the
    warm-up's end and the walk's end in one turn (starved) measures from the turn of its first phase; a walk
    decided within the warm-up has no window."""
    import time
    from rabbit_control.graph.bringup import CpuWindow
    from rabbit_control.graph.processes import ProcessGroup

    def turns(window, cycles):   # the monitor's loop: the newest phase cycle it has seen at each turn
        latest = {"first_phase_cycle": -1, "phase_cycle": -1}
        for c in cycles:
            latest["phase_cycle"] = c
            if latest["first_phase_cycle"] < 0:
                latest["first_phase_cycle"] = c
            window.walking(latest)
            time.sleep(0.05)
        window.decided(latest)
        return window.summary()

    with ProcessGroup(tmp_path) as group:
        group.start_argv("busy", [sys.executable, "-c", "while True: pass"])
        time.sleep(0.2)
        s = turns(CpuWindow(group, warmup_cycles=200), [0, 100, 250, 400, 600])
        assert s["cpu_window_cycles"] == 600 - 250 and _positive(s["cpu_window_s"]), s
        assert set(s["cpu_us_per_cycle"]) == {"busy", "monitor (this process)"}, s
        # the child spun for the window's wall time, on (at most) one CPU
        assert 0 < s["cpu_us_per_cycle"]["busy"] * 350 * 1e-6 <= s["cpu_window_s"] * 1.05 + 0.01, s
        starved = turns(CpuWindow(group, warmup_cycles=200), [0, 50, 614])
        assert starved["cpu_window_cycles"] == 614 and _positive(starved["cpu_us_per_cycle"]["busy"]), starved
        assert turns(CpuWindow(group, warmup_cycles=200), [0, 100, 150]) == \
            {"cpu_us_per_cycle": {}, "cpu_window_cycles": 0, "cpu_window_s": 0.0}
        assert turns(CpuWindow(group, warmup_cycles=200), [614])["cpu_window_cycles"] == 0   # saw nothing before


FLOOR = ("pingpong_raw", "ring_raw", "ring_typed", "ring_codec")


def _check_floor(fl: dict) -> None:
    """Each floor measurement ran through every process it names and its figures describe the same cycles."""
    for k in FLOOR:
        v = fl[k]
        assert _positive(v["cycles_per_s"]) and v["cycles"] > 0, k
        assert v["wall_s"] == pytest.approx(v["cycles"] / v["cycles_per_s"]), k
        assert _positive(v["loop_p50_us"]) and v["loop_p50_us"] <= v["loop_p99_us"] <= v["loop_max_us"], k
        # a cycle's wall time is its loop plus the head's few steps between loops
        assert v["loop_mean_us"] <= 1e6 / v["cycles_per_s"] <= 2.0 * v["loop_mean_us"], k
        cpu = v["cpu_us_per_cycle"]
        assert list(cpu) == ["bridge (head)", *NODES[:1 if k == "pingpong_raw" else 4]], k
        assert all(_positive(c) for c in cpu.values()), (k, cpu)  # every relay did work in the window
        assert v["cpu_us_per_cycle_total"] == pytest.approx(sum(cpu.values())), k


@pytest.mark.graph
def test_progress_counts_every_measurement_on_stderr(bench):
    _, out, err = bench
    # --quick, both arrangements: floor, node compute, 2 x (baseline, ring_raw, lockstep, real-time floor,
    # realtime), ring_raw + lockstep recording, real-time floor + realtime recording
    assert "\r" not in err and "bench: 0/16 measurements (0 %)" in err, err[-3000:]
    assert "bench: 16/16 measurements (100 %)" in err and "bench:" not in out, err[-3000:]


@pytest.mark.graph
def test_transport_floor_and_every_lockstep_figure_against_the_raw_ring(bench):
    r, out, _ = bench
    _check_floor(r["transport_floor"])
    for name in (*ARRANGEMENTS, "composed_recording"):
        ls = r["lockstep"][name]
        before = ls["ring_raw_before"]
        assert _positive(before["cycles_per_s"]) and len(before["cpu_us_per_cycle"]) == 5, name
        assert _positive(ls["ratio_to_ring_raw"]), name
        assert ls["ratio_to_ring_raw"] == pytest.approx(ls["cycles_per_s"] / before["cycles_per_s"]), name
    assert f"{r['transport_floor']['ring_raw']['cycles_per_s']:.0f}" in out
    assert f"{r['lockstep']['processes']['ratio_to_ring_raw']:.2f}" in out


@pytest.mark.graph
def test_floor_only_needs_nothing_of_the_graph(tmp_path):
    path = tmp_path / "floor.json"
    proc = subprocess.run([sys.executable, "-m", "rabbit_control.cli", "bench", "--quick", "--floor-only", "--json",
                           str(path), "--out-dir", str(tmp_path / "runs")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    r = json.loads(path.read_text())
    _check_floor(r["transport_floor"])
    assert "lockstep" not in r and "realtime" not in r
    assert f"{r['transport_floor']['ring_typed']['cycles_per_s']:.0f}" in proc.stdout
    # progress off a terminal: plain lines on stderr counting the measurements; -q: none, the same table
    assert "\r" not in proc.stderr and "bench: 0/1 measurements (0 %)" in proc.stderr, proc.stderr
    assert "bench: 1/1 measurements (100 %)" in proc.stderr and "  transport floor: " in proc.stdout
    quiet = subprocess.run([sys.executable, "-m", "rabbit_control.cli", "bench", "--quick", "--floor-only", "-q",
                            "--out-dir", str(tmp_path / "quiet")], capture_output=True, text=True, timeout=120)
    assert quiet.returncode == 0, quiet.stdout[-3000:] + quiet.stderr[-3000:]
    assert "bench:" not in quiet.stderr and "transport floor: head" not in quiet.stdout
    assert quiet.stdout.startswith("| transport floor"), quiet.stdout[:500]   # the table, first


class _FakePublisher:
    def __init__(self, subscribers: int, log: list):
        self.subscribers, self.log = subscribers, log

    def get_subscription_count(self) -> int:
        return self.subscribers

    def publish(self, msg) -> None:
        self.log.append(("middleware", msg))


class _Plain(_FakePublisher):
    def publish(self, msg) -> None:
        self.log.append(("command", msg))


def test_local_bus_delivers_in_process_first_and_to_the_middleware_only_when_someone_listens():
    log: list = []
    bus = LocalBus(["/a"])
    pub = bus.publisher("/a", _FakePublisher(1, log))
    bus.subscribe("/a", lambda m: log.append(("first", m)))
    bus.subscribe("/a", lambda m: log.append(("second", m)))  # subscribed after the publisher was made
    pub.publish("m1")
    assert log == [("first", "m1"), ("second", "m1"), ("middleware", "m1")]
    log.clear()
    quiet = LocalBus(["/b"])
    p2 = quiet.publisher("/b", _FakePublisher(0, log))
    quiet.subscribe("/b", lambda m: log.append(("local", m)))
    p2.publish("m2")
    assert log == [("local", "m2")]


def test_local_bus_sends_observer_copies_after_the_entry_callback_so_the_command_goes_first():
    log: list = []
    bus = LocalBus(["/state", "/phase"])
    state, phase = bus.publisher("/state", _FakePublisher(1, log)), bus.publisher("/phase", _FakePublisher(1, log))
    command = _Plain(1, log)
    bus.subscribe("/state", lambda m: None)
    bus.subscribe("/phase", lambda m: command.publish(f"u{m[-1]}"))  # the controller answers the phase

    def on_sensors(msg):  # the driver's middleware callback: a chain of in-process publications
        state.publish(f"state{msg}")
        phase.publish(f"phase{msg}")

    bus.entry(on_sensors)("1")
    assert log == [("command", "u1"), ("middleware", "state1"), ("middleware", "phase1")]


def _fake_measurements(monkeypatch, calls: list) -> None:
    """Every measurement of `rabbit bench` replaced by a fake that only records that it ran (no process)."""
    from rabbit_control.graph import bench, floor

    def lockstep(arr, ex, cycles, log_dir, **kw):
        calls.append(("lockstep", arr, "record" in kw))
        return {"cycles_per_s": 500.0, "cpu_us_per_cycle": {"sim_bridge": 100.0, "recorder": 50.0}}

    def realtime(arr, seconds, log_dir, **kw):
        calls.append(("realtime", arr, "record" in kw))
        return {"deadline_miss_ratio": 0.01, "latency_p50_ms": 1.0, "latency_p99_ms": 2.0}

    def transport(log_dir, *, measurements=floor.MEASUREMENTS, progress=None, **kw):
        calls.append(("transport_floor", tuple(measurements)))
        if progress is not None:   # as the real one: its measurement in words
            progress(f"transport floor: {', '.join(measurements)}")
        return {m: {"cycles_per_s": 1000.0} for m in measurements}

    monkeypatch.setattr(floor, "transport_floor", transport)
    monkeypatch.setattr(floor, "realtime_floor", lambda shape, *a, **kw: calls.append(("realtime_floor", shape))
                        or {"deadline_miss_ratio": 0.005})
    monkeypatch.setattr(bench, "transport_baseline", lambda arr, ex, *a, **kw: calls.append(("baseline", arr, ex))
                        or {"cycles_per_s": 800.0})
    monkeypatch.setattr(bench, "lockstep_throughput", lockstep)
    monkeypatch.setattr(bench, "realtime_walk", realtime)
    monkeypatch.setattr(bench, "core_compute", lambda steps: calls.append(("core_compute",))
                        or {"cores": {}, "plant": {}, "walk": {}})
    monkeypatch.setattr(bench, "realtime_scheduling_permitted", lambda: "permitted")


@pytest.mark.parametrize("quick, arrangements, floor_only, expected", [
    (True, ARRANGEMENTS, False, 16), (False, ARRANGEMENTS, False, 18), (True, ("composed",), False, 11),
    (False, ("processes",), False, 12), (True, ARRANGEMENTS, True, 1)])
def test_the_progress_total_is_the_number_of_measurements_the_bench_runs(tmp_path, monkeypatch, quick, arrangements,
                                                                          floor_only, expected):
    """The total of bench's progress line is the length of its plan, not a formula beside it: every
    configuration (the full run's extra executor included, which CI's --quick never runs) counts what
    it starts, one progress line each, and ends at total/total."""
    import io
    from rabbit_control.graph.bench import run_bench
    calls: list = []
    _fake_measurements(monkeypatch, calls)
    said: list = []
    err = io.StringIO()
    res = run_bench(quick=quick, out_dir=tmp_path, arrangements=arrangements, floor_only=floor_only,
                    progress=said.append, progress_stream=err)
    assert len(calls) == len(said) == expected, (calls, said)
    lines = err.getvalue().splitlines()
    assert lines[0].startswith(f"bench: 0/{expected} measurements (0 %)"), lines
    assert lines[-1].startswith(f"bench: {expected}/{expected} measurements (100 %)"), lines
    assert [ln.split(", ETA ", 1)[0].split(":", 1)[1].split()[0] for ln in lines] == \
        [f"{i}/{expected}" for i in range(expected + 1)]
    if not floor_only:
        comp = "composed" if "composed" in arrangements else arrangements[0]
        assert set(res["lockstep"]) == {*arrangements, f"{comp}_recording"} == set(res["realtime"])
        assert set(res["transport_baseline"]) == set(arrangements)
        assert res["recorder"]["arrangement"] == comp
