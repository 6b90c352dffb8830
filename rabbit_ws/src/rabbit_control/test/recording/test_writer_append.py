"""BagWriter.append (the recorder's hot path) writes the same bytes as mcap's Writer.add_message."""
from __future__ import annotations

import random

from rabbit_control.recording.reader import BagReader
from rabbit_control.recording.writer import BagWriter


def _record(path, *, hot: bool, via_append: bool) -> bytes:
    w = BagWriter(path, chunk_size=4096)
    w.add_topic("/a", "std_msgs/msg/String")
    w.add_topic("/b", "rosgraph_msgs/msg/Clock")
    if not hot:
        w._chunk = None       # every message through mcap's Writer.add_message
    r = random.Random(7)
    handles = {t: w.channel(t) for t in ("/a", "/b")}
    for k in range(3000):
        t = "/a" if r.random() < 0.5 else "/b"
        data = bytes(r.randrange(256) for _ in range(r.randrange(0, 60)))
        log = 1000 + 7 * k - r.randrange(5)      # log times slightly out of order, as received
        if via_append:
            w.append(handles[t], data, log, k)
            w.flush_if_due(k * 0.001)
        else:
            w.write(t, data, log, k, now_s=k * 0.001)
    w.close()
    return path.read_bytes()


def test_append_and_write_give_the_bytes_of_mcaps_add_message(tmp_path):
    ref = _record(tmp_path / "ref" / "x.mcap", hot=False, via_append=False)
    assert _record(tmp_path / "write" / "x.mcap", hot=True, via_append=False) == ref
    assert _record(tmp_path / "append" / "x.mcap", hot=True, via_append=True) == ref
    r = BagReader(tmp_path / "append" / "x.mcap")
    assert r.message_count == 3000 and r.damage == []
