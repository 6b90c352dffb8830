"""rabbit_runtime.trace: with RABBIT_TRACE_DIR a process keeps one event per control-path message --
taken (before decoding, stamped with the message's own stamp), publishing (when the call began) -- and
writes them at exit; without it nothing is kept. Run in fresh interpreters: the switch is read at import."""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent("""
    import time
    from rabbit_runtime import trace
    from rabbit_runtime.codec import codec_for
    from rabbit_runtime.lean import RecordPublisher, decoding

    class Pub:
        topic_name = "/rabbit/hw/command"
        def publish(self, data):
            time.sleep(0.001)        # a publish that takes a while: the event has its start
        def get_subscription_count(self):
            return 1

    class Diag:
        def error(self, key, message):
            raise AssertionError(message)

    c = codec_for("rabbit_msgs/msg/MotorCommand")
    rec = c.Record(3, 4500000, "", 2, (1.0, 2.0, 3.0, 4.0), 2)
    data = c.encode(*rec)
    got = []
    decoding(c, "/rabbit/hw/command", got.append, Diag())(data)
    t_before = time.monotonic_ns()
    rp = RecordPublisher(Pub(), c)
    rp.publish(rec)
    rp.publish_bytes(data)
    print(trace.ON, len(trace.EVENTS), t_before, len(got))
""")


def _run(tmp_path, env_dir):
    import os
    env = {k: v for k, v in os.environ.items() if k != "RABBIT_TRACE_DIR"}
    if env_dir is not None:
        env["RABBIT_TRACE_DIR"] = str(env_dir)
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, cwd=tmp_path,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    on, n, t_before, got = out.stdout.split()
    return on == "True", int(n), int(t_before), int(got)


def test_events_are_kept_per_message_with_its_stamp_and_written_at_exit(tmp_path):
    on, n, t_before, got = _run(tmp_path, tmp_path / "trace")
    assert on and n == 3 and got == 1
    files = list((tmp_path / "trace").glob("*.json"))
    assert len(files) == 1
    j = json.loads(files[0].read_text())
    stamp = 3 * 1_000_000_000 + 4_500_000
    (t_in, topic_in, kind_in, s_in), (t_out, topic_out, kind_out, s_out), (t_raw, _, kind_raw, s_raw) = j["events"]
    from rabbit_runtime import trace
    assert (topic_in, kind_in, s_in) == ("/rabbit/hw/command", trace.TAKEN, stamp)
    assert (topic_out, kind_out, s_out) == ("/rabbit/hw/command", trace.PUBLISHING, stamp)
    assert (kind_raw, s_raw) == (trace.PUBLISHING, stamp)           # bytes: the stamp read from the CDR header
    assert t_in < t_before <= t_out                                # taken before; the publish began after
    assert t_raw - t_out >= 1_000_000                              # the time the call began, not its end


def test_nothing_is_kept_or_written_without_the_switch(tmp_path):
    on, n, _, got = _run(tmp_path, None)
    assert not on and n == 0 and got == 1
    assert not list(tmp_path.glob("**/*.json"))
