"""Progress lines: total, rate, ETA; refreshed on a terminal, plain lines every few seconds off one."""
import io

from rabbit_control.progress import ProgressLine


class _Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_off_a_terminal_one_plain_line_every_few_seconds_with_total_rate_and_eta():
    out, clock = io.StringIO(), _Clock()
    p = ProgressLine("walk", 100, "steps", stream=out, every_s=5.0, clock=clock)
    for k in range(1, 21):
        clock.t = k * 1.0          # one step a second
        p.update(k)
    p.close()
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue() and len(lines) == 4          # at 1, 6, 11, 16 s
    assert lines[-1] == "walk: 16/100 steps (16 %), 1.00 steps/s, ETA 84 s"


def test_on_a_terminal_the_line_is_redrawn_with_a_bar_and_ends_with_a_newline():
    out, clock = _Tty(), _Clock()
    p = ProgressLine("verify", 10, "cycles", stream=out, clock=clock)
    clock.t = 1.0
    p.update(5, "ok")
    p.close()
    text = out.getvalue()
    assert text.startswith("\r\x1b[K") and text.endswith("\n")
    assert "[##########..........] 5/10 cycles (50 %), 5.00 cycles/s, ETA 1 s, ok" in text


def test_quiet_prints_nothing():
    out = io.StringIO()
    p = ProgressLine("walk", 10, "steps", stream=out, quiet=True)
    p.update(3, force=True)
    p.close()
    assert out.getvalue() == ""


def test_clear_erases_a_drawn_bar_so_other_output_starts_on_a_clean_line():
    out, clock = _Tty(), _Clock()
    p = ProgressLine("gait library", 5, "gaits", stream=out, clock=clock)
    p.clear()                                   # nothing drawn yet: nothing to erase
    assert out.getvalue() == ""
    clock.t = 1.0
    p.update(1, "walk_0p60")
    p.clear()
    assert out.getvalue().endswith("\r\x1b[K")
    p.close()                                   # the bar was erased: no newline left behind
    assert not out.getvalue().endswith("\n")
    plain = io.StringIO()
    q = ProgressLine("bench", 3, "measurements", stream=plain)
    q.update(1, force=True)
    before = plain.getvalue()
    q.clear()                                   # off a terminal: lines are never erased
    assert plain.getvalue() == before and "\r" not in before
