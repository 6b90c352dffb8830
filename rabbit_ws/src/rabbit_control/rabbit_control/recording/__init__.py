"""Recording in rosbag2's MCAP layout, reading (with recovery), and replay verification.

    BagWriter(path, ...).add_topic(name, type, qos); .write(topic, cdr, log_ns, pub_ns, now_s=...)
    BagReader(path, recover=False).topics / .messages() / .decoded()
    verify.compare(recorded, produced) -> Divergence | None
"""
from rabbit_control.recording.qos import QosProfile
from rabbit_control.recording.reader import BagMessage, BagReader, Damage, TopicInfo
from rabbit_control.recording.verify import Divergence, Verifier, compare
from rabbit_control.recording.writer import BagWriter

__all__ = ["BagWriter", "BagReader", "BagMessage", "TopicInfo", "Damage", "QosProfile", "Divergence",
           "Verifier", "compare"]
