"""A recording's losses, each per-cycle topic against what was published on it (graph.bringup.recording_losses)."""
from rabbit_control.graph.bringup import recording_losses


def test_a_sample_the_graph_skipped_is_not_a_recorder_loss_and_a_missing_count_falls_back_to_the_bridge():
    recorded = {"/rabbit/hw/sensors": 1000, "/rabbit/sim/plant": 999, "/rabbit/phase": 985, "/rabbit/hw/command": 980,
                "/rabbit/state": 990, "/diagnostics": 12}
    published = {"/rabbit/phase": 985, "/rabbit/hw/command": 983}     # the commutation skipped 15 samples
    r = recording_losses(recorded, 1000, published)
    assert r["lost"] == {"/rabbit/hw/command": 3, "/rabbit/state": 10}
    assert r["lost_reference"]["/rabbit/phase"] == "published by its node"
    assert r["lost_reference"]["/rabbit/state"] == "samples the bridge published"   # its node left no count
    assert r["published"] == {"/rabbit/hw/sensors": 1000, "/rabbit/sim/plant": 1000, "/rabbit/phase": 985,
                              "/rabbit/hw/command": 983, "/rabbit/state": 1000}
    assert "/diagnostics" not in r["published"]                       # not a per-cycle topic
    # the bridge's last sample's answers may be in flight when it stopped: one short is no loss
    assert "/rabbit/sim/plant" not in r["lost"]


def test_the_bridges_topics_are_counted_against_the_bridges_own_counts():
    """The bridge's final counters say what it handed to the middleware per topic (re-publications of a
    waiting sample in, the truth only once someone subscribed): its topics' losses are exact, as a node's."""
    from rabbit_control.graph.bringup import _bridge_publication_counts
    final = {"samples_published": 1000,
             "published": {"/robot1/rabbit/hw/sensors": 1004, "/robot1/rabbit/sim/plant": 990, "/robot1/clock": 0}}
    bridge = _bridge_publication_counts(final, "/robot1")
    assert bridge == {"/rabbit/hw/sensors": 1004, "/rabbit/sim/plant": 990, "/clock": 0}
    r = recording_losses({"/rabbit/hw/sensors": 1003, "/rabbit/sim/plant": 990}, 1000, bridge)
    assert r["lost"] == {"/rabbit/hw/sensors": 1}                  # one short of 1004 is a loss: the count is exact
    assert r["lost_reference"] == {"/rabbit/hw/sensors": "published by its node", "/rabbit/sim/plant": "published by its node"}
    assert r["published"] == {"/rabbit/hw/sensors": 1004, "/rabbit/sim/plant": 990}
    assert _bridge_publication_counts({"samples_published": 3}) == {}   # counters without them: the fallback
