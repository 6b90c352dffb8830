"""Contact switches: exact without bounce; with bounce they chatter only just after a contact
change, reproducibly for a seed."""
from rabbit_sim_bridge.io.switches import ContactSwitches

PERIOD_S = 0.0015


def _contact_history():
    # Left foot lands at sample 20 and lifts at sample 60; the right one stays down.
    return [((20 <= k < 60), True) for k in range(100)]


def _read_all(switches):
    switches.reset((False, True), 0.0)
    return [switches.read(c, k * PERIOD_S) for k, c in enumerate(_contact_history())]


def test_switches_without_bounce_read_the_true_contact():
    readings = _read_all(ContactSwitches(bounce_s=0.0, chatter_probability=0.5, seed=1))
    assert readings == _contact_history()


def test_bouncing_switch_chatters_only_within_the_bounce_time_after_a_change():
    bounce_s = 0.006  # 4 samples
    readings = _read_all(ContactSwitches(bounce_s=bounce_s, chatter_probability=0.5, seed=1))
    truth = _contact_history()
    wrong = [k for k, (r, t) in enumerate(zip(readings, truth)) if r != t]
    assert wrong, "with p = 0.5 over 8 samples some chatter is expected for this seed"
    for k in wrong:
        since_change = min(abs(k - 20), abs(k - 60)) * PERIOD_S
        assert k >= 20 and since_change < bounce_s
        assert readings[k][1] is True, "the right switch never changed and never chatters"


def test_bounce_is_reproducible_for_a_seed():
    a = _read_all(ContactSwitches(bounce_s=0.006, chatter_probability=0.5, seed=7))
    b = _read_all(ContactSwitches(bounce_s=0.006, chatter_probability=0.5, seed=7))
    assert a == b
