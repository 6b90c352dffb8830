"""serve_until: the real-time bridge's wait for its tick, with and without the poll for its command."""
from rabbit_runtime.executor import serve_until


class _Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


class _Executor:
    """spin_once advances the clock: by the timeout when it blocks, by 10 us when it polls; it delivers the
    command (``answer_at``) when the clock passes it."""

    def __init__(self, clock, answer_at=None):
        self.clock, self.answer_at, self.calls, self.answered = clock, answer_at, [], False

    def spin_once(self, timeout_sec):
        self.calls.append((self.clock.t, timeout_sec))
        step = timeout_sec if timeout_sec > 0.0 else 10e-6
        if self.answer_at is not None and not self.answered and self.clock.t + step >= self.answer_at:
            self.clock.t, self.answered = max(self.clock.t, self.answer_at), True   # a blocking wait returns on it
            return
        self.clock.t += step


def test_without_a_poll_it_blocks_until_the_margin_then_polls_until_the_deadline():
    c = _Clock()
    ex = _Executor(c)
    serve_until(ex, 1.5e-3, 0.3e-3, c)
    assert ex.calls[0][0] == 0.0 and abs(ex.calls[0][1] - 1.2e-3) < 1e-12   # one blocking wait, to the margin
    assert all(t == 0.0 for _, t in ex.calls[1:])             # then polls
    assert c.t >= 1.5e-3 and ex.calls[-1][0] < 1.5e-3


def test_it_polls_for_the_command_then_blocks_once_it_is_in():
    c = _Clock()
    ex = _Executor(c, answer_at=0.55e-3)
    serve_until(ex, 1.5e-3, 0.3e-3, c, poll_until=1.2e-3, answered=lambda: ex.answered)
    before = [(t, to) for t, to in ex.calls if t < 0.55e-3]
    assert before and all(to == 0.0 for _, to in before)      # no blocking wait while the command is awaited
    taken = ex.calls[len(before)]                             # the first call after the command came
    assert taken[0] >= 0.55e-3 and taken[1] > 0.0             # then it blocks, to the margin
    assert abs(taken[0] + taken[1] - 1.2e-3) < 1e-12


def test_the_poll_ends_at_its_window_when_no_command_comes():
    c = _Clock()
    ex = _Executor(c)
    serve_until(ex, 1.5e-3, 0.3e-3, c, poll_until=0.8e-3, answered=lambda: False)
    polls = [t for t, to in ex.calls if t < 0.8e-3]
    assert polls and all(to == 0.0 for t, to in ex.calls if t < 0.8e-3)
    after = [(t, to) for t, to in ex.calls if t >= 0.8e-3]
    assert after[0][1] > 0.0                                  # a blocking wait once the window is over
    assert c.t >= 1.5e-3


def test_before_its_window_opens_it_blocks_until_then():
    c = _Clock()
    ex = _Executor(c, answer_at=0.55e-3)
    serve_until(ex, 1.5e-3, 0.3e-3, c, poll_from=0.3e-3, poll_until=1.2e-3, answered=lambda: ex.answered)
    assert ex.calls[0][0] == 0.0 and abs(ex.calls[0][1] - 0.3e-3) < 1e-12    # one blocking wait, to the window
    window = [(t, to) for t, to in ex.calls if 0.3e-3 - 1e-12 <= t < 0.55e-3]
    assert window and all(to == 0.0 for _, to in window)                    # polls inside it
