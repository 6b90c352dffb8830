"""The 5-process real-time ring (the floor's shape), relays dispatching by the EventsExecutor or in
Fast DDS's receive thread (docs/PERFORMANCE.md, "One process per node in real time", item 4).

    ROS_DOMAIN_ID=97 chrt -f 80 python tools/ring_receive_thread.py events|listener N_RELAYS SECONDS

``listener``: each relay's subscription belongs to a node no executor serves, and its Python
callback is registered with rcl_subscription_set_on_new_message_callback (ctypes on the venv's
librcl), so it runs in the middleware's receive thread and publishes from there; ``events``: the
relays' EventsExecutor. A head ticks every 1.5 ms (serve until 0.3 ms before, then poll) and times
each answer; prints misses and latency p50 / p99. Run from the project root after ``. ./env.sh``,
in a ROS_DOMAIN_ID of its own, with the environment rabbit_runtime.network.local_graph_environment
gives (the graph's Fast DDS profile). A measurement, not part of the graph.
"""
import ctypes
import os
import sys
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.experimental.events_executor import EventsExecutor
from rabbit_msgs.msg import RawSensors
from rclpy.serialization import serialize_message

mode, n_relays, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
PERIOD = 0.0015
LIB = os.path.join(os.environ["VIRTUAL_ENV"], "lib", "librcl.so")

def relay(i):
    rclpy.init()
    node = rclpy.create_node(f'rt_relay{i}')
    pub = node.create_publisher(RawSensors, f'/rt/t{i+1}', qos)
    if mode == "events":
        node.create_subscription(RawSensors, f'/rt/t{i}', pub.publish, qos, raw=True)
        e = EventsExecutor()
        e.add_node(node)
        t_end = time.time() + seconds + 30
        while time.time() < t_end:
            e.spin_once(timeout_sec=0.1)
        return
    quiet = rclpy.create_node(f'_rt_relay{i}_in')
    sub = quiet.create_subscription(RawSensors, f'/rt/t{i}', lambda m: None, qos, raw=True)
    lib = ctypes.CDLL(LIB)
    CB = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_size_t)
    f = lib.rcl_subscription_set_on_new_message_callback
    f.argtypes = [ctypes.c_void_p, CB, ctypes.c_void_p]
    f.restype = ctypes.c_int
    take, publish = sub.handle.take_message, pub.publish
    def on_new(_u, _n):
        while True:
            got = take(RawSensors, True)
            if got is None:
                return
            publish(got[0])
    cb = CB(on_new)
    assert f(sub.handle.pointer, cb, None) == 0
    time.sleep(seconds + 30)

def head():
    rclpy.init()
    node = rclpy.create_node('rt_head')
    pub = node.create_publisher(RawSensors, '/rt/t0', qos)
    back = []
    node.create_subscription(RawSensors, f'/rt/t{n_relays}', lambda m: back.append(time.monotonic()), qos, raw=True)
    e = EventsExecutor()
    e.add_node(node)
    while pub.get_subscription_count() == 0 or node.count_publishers(f'/rt/t{n_relays}') == 0:
        e.spin_once(timeout_sec=0.05)
    time.sleep(1.0)
    blob = serialize_message(RawSensors())
    n, miss, lat = int(seconds / PERIOD), 0, []
    t0 = time.monotonic() + 0.01
    for k in range(n):
        tick = t0 + k * PERIOD
        while time.monotonic() < tick - 0.0003:
            e.spin_once(timeout_sec=max(0.0, tick - 0.0003 - time.monotonic()))
        while time.monotonic() < tick:
            pass
        before, sent = len(back), time.monotonic()
        pub.publish(blob)
        nxt = tick + PERIOD
        while len(back) == before and time.monotonic() < nxt:
            e.spin_once(timeout_sec=max(0.0, nxt - time.monotonic()))
        if len(back) == before:
            miss += 1
        else:
            lat.append(back[before] - sent)
    lat.sort()
    print(f"{mode} ring, {n_relays} relays, {seconds:.0f} s: misses {miss/n:.2%}, "
          f"latency p50 {lat[len(lat)//2]*1e3:.3f} ms, p99 {lat[int(len(lat)*.99)]*1e3:.3f} ms", flush=True)

kids = []
for i in range(n_relays):
    pid = os.fork()
    if pid == 0:
        relay(i)
        os._exit(0)
    kids.append(pid)
time.sleep(1.5)
try:
    head()
finally:
    for p in kids:
        os.kill(p, 9)
        os.waitpid(p, 0)
