"""`rabbit gait library` progress: a ProgressLine of the library's gaits, told the gait being designed and
its iteration; the line per gait written is the caller's (stdout), the bar erased before it on a terminal."""
import io
from types import SimpleNamespace

from rabbit_control.hzd import library
from rabbit_control.progress import ProgressLine


class _Tty(io.StringIO):
    def isatty(self):
        return True


def _fake_design(spec, rabbit, start=None, on_iteration=None):
    for k in (1, 2):
        on_iteration(k, 100.0 * k, 1e-3 / k, 10 * k)
    figures = {"speed_mps": spec.speed_mps, "step_length_m": spec.step_length_m or 0.0, "delta_zero_sq": 0.5,
               "cost_J": 1.0}
    return SimpleNamespace(feasible=True, gait=SimpleNamespace(figures=figures, save=lambda path: None),
                           iterations=2, elapsed_s=0.1)


def test_the_meter_counts_gaits_and_names_the_one_being_designed(monkeypatch, tmp_path):
    monkeypatch.setattr(library, "design_gait", _fake_design)
    monkeypatch.setattr(library, "load_gait", lambda path, model=None: None)
    err, lines = io.StringIO(), []
    meter = ProgressLine("gait library", len(library.LIBRARY), "gaits", stream=err, every_s=0.0)
    library.build_library(tmp_path, rabbit=object(), progress=lines.append, meter=meter)
    text = err.getvalue()
    n = len(library.LIBRARY)
    assert "\r" not in text and len(lines) == n
    assert f"gait library: 0/{n} gaits (0 %)" in text and "walk_0p75: iteration 2, J 200.0" in text
    assert text.splitlines()[-1].startswith(f"gait library: {n}/{n} gaits (100 %)")


def test_on_a_terminal_the_bar_is_erased_before_each_gait_line_and_quiet_prints_nothing(monkeypatch, tmp_path):
    monkeypatch.setattr(library, "design_gait", _fake_design)
    monkeypatch.setattr(library, "load_gait", lambda path, model=None: None)
    tty = _Tty()
    order = []
    library.build_library(tmp_path, rabbit=object(), progress=lambda line: order.append(tty.getvalue()),
                          meter=ProgressLine("gait library", len(library.LIBRARY), "gaits", stream=tty))
    assert all(seen.endswith("\r\x1b[K") for seen in order)     # nothing of the bar left on the line
    assert tty.getvalue().endswith("\n")
    quiet = io.StringIO()
    library.build_library(tmp_path, rabbit=object(), progress=lambda line: None,
                          meter=ProgressLine("gait library", len(library.LIBRARY), "gaits", stream=quiet, quiet=True))
    assert quiet.getvalue() == ""
