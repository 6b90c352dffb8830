"""CycleJoin: the join that makes lockstep deterministic, tested directly."""
import itertools
import random

from rabbit_runtime.join import CycleJoin


def _run(events, topics=("a", "b", "c"), keep=8):
    fired = []
    j = CycleJoin(topics, lambda k, slot: fired.append((k, tuple(sorted(slot.items())))), keep=keep)
    for topic, cycle in events:
        j.add(topic, cycle, f"{topic}{cycle}")
    return fired, j


def test_fires_once_per_cycle_with_every_input_whatever_the_delivery_order():
    events = [(t, k) for k in range(5) for t in ("a", "b", "c")]
    reference, _ = _run(events)
    assert [k for k, _ in reference] == list(range(5))
    assert all(dict(slot) == {t: f"{t}{k}" for t in "abc"} for k, slot in reference)
    rng = random.Random(1)
    for _ in range(200):
        # DDS may reorder topics within a cycle, but each topic arrives in its own cycle order
        order = []
        queues = {t: [(t, k) for k in range(5)] for t in "abc"}
        while any(queues.values()):
            t = rng.choice([t for t in queues if queues[t]])
            order.append(queues[t].pop(0))
        assert _run(order)[0] == reference


def test_every_permutation_of_one_cycle_gives_the_same_slot():
    slots = {tuple(_run(list(p))[0]) for p in itertools.permutations([("a", 3), ("b", 3), ("c", 3)])}
    assert len(slots) == 1


def test_an_incomplete_older_cycle_is_dropped_and_counted_when_a_newer_one_completes():
    fired, j = _run([("a", 0), ("a", 1), ("b", 1), ("c", 1)])
    assert [k for k, _ in fired] == [1] and j.dropped == 1 and j.pending == {}
    late = _run([("a", 0), ("a", 1), ("b", 1), ("c", 1), ("b", 0), ("c", 0)])[0]
    assert [k for k, _ in late] == [1], "inputs of a cycle older than the last fired are ignored"


def test_at_most_keep_incomplete_cycles_are_held():
    fired, j = _run([("a", k) for k in range(20)], keep=4)
    assert fired == [] and len(j.pending) <= 5 and j.dropped == 20 - len(j.pending)
    assert min(j.pending) == 20 - len(j.pending), "the oldest go first"


def test_a_duplicate_of_a_fired_cycle_does_not_fire_again():
    fired, _ = _run([("a", 0), ("b", 0), ("c", 0), ("a", 0), ("b", 0), ("c", 0)])
    assert len(fired) == 1
