"""Build the whole report of one recording: every figure it allows, and the summary."""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from rabbit_control.errors import RecordingError
from rabbit_control.recording.reader import BagReader
from rabbit_control.report import animation, figures
from rabbit_control.report.data import load_run
from rabbit_control.report.summary import summarise, write_summary


@dataclass
class Report:
    """What was written (name -> path) and what was skipped (name -> why)."""

    out_dir: Path
    written: dict[str, Path] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    summary: dict = field(default_factory=dict)


def _robot(params_file: Optional[Path]):
    """(parameters, stick kinematics) from rabbit_description, or (None, None) if unavailable."""
    try:
        from rabbit_description.parameters import load_parameters
    except ImportError:
        return None, None
    params = load_parameters(params_file)
    return params, animation.StickKinematics(params)


def build_report(path: str | os.PathLike[str], out_dir: str | os.PathLike[str], *, recover: bool = False,
                 gif: bool = True, gif_frames: int = 120, params_file: Optional[Path] = None,
                 settle_steps: int = 10, quiet: bool = False, progress_stream=None) -> Report:
    """Read the recording, write its PNG figures, the GIF and summary.{txt,json} into ``out_dir``.

    Progress (``rabbit_control.progress.ProgressLine``, to ``progress_stream``, default stderr): the
    messages read (total from the bag's summary), then the figures drawn; ``quiet``: none."""
    from rabbit_control.progress import ProgressLine
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RecordingError(f"{out}: cannot create the report directory ({exc.strerror})") from None
    reader = BagReader(path, recover=recover)
    run = load_run(reader, progress=ProgressLine("report, reading", reader.message_count, "messages",
                                                 quiet=quiet, stream=progress_stream))
    params, kin = _robot(params_file)
    model = kin.model if kin is not None else None
    limit = params.torque_limit_nm if params else None
    weight = params.total_mass_kg * params.gravity_mps2 if params else None
    rep = Report(out_dir=out)
    jobs = {
        "joint_tracking": (lambda: figures.joint_tracking(run, out), "/rabbit/hzd/status"),
        "joint_angles": (lambda: figures.joint_angles(run, out), "/rabbit/sim/joint_states"),
        "torques": (lambda: figures.torques(run, out, limit_nm=limit), "/rabbit/hw/command"),
        "limit_cycle": (lambda: figures.limit_cycle(run, out, model), "/rabbit/sim/joint_states or /rabbit/state"),
        "poincare": (lambda: figures.poincare(run, out, model),
                     "/rabbit/phase (two impacts) and /rabbit/sim/joint_states or /rabbit/state"),
        "ground_forces": (lambda: figures.ground_forces(run, out, weight_n=weight), "/rabbit/sim/plant"),
    }
    if kin is not None:
        jobs["stick_strip"] = (lambda: animation.stick_strip(run, out, kin), "/rabbit/sim/joint_states")
        if gif:
            jobs["walk_gif"] = (lambda: animation.walk_gif(run, out, kin, max_frames=gif_frames), "/rabbit/sim/joint_states")
    else:
        rep.skipped["stick_strip"] = rep.skipped["walk_gif"] = "rabbit_description not importable"
    drawing = ProgressLine("report, figures", len(jobs), "figures", quiet=quiet, stream=progress_stream)
    for i, (name, (make, needs)) in enumerate(jobs.items()):
        drawing.update(i, name)
        written = make()
        if written is None:
            why = [f"{t} was recorded but skipped ({r})" for t, r in run.skipped.items() if t in needs.split()]
            rep.skipped[name] = f"needs {needs}" + (f": {'; '.join(why)}" if why else "")
        else:
            rep.written[name] = written
    drawing.update(len(jobs), force=True)
    drawing.close()
    rep.summary = summarise(run, mass_kg=params.total_mass_kg if params else None,
                            g_mps2=params.gravity_mps2 if params else None, model=model, settle_steps=settle_steps)
    rep.summary["figures"] = {k: p.name for k, p in rep.written.items()}
    rep.summary["figures_skipped"] = dict(rep.skipped)
    rep.written["summary.json"], rep.written["summary.txt"] = write_summary(rep.summary, out)
    return rep


__all__ = ["Report", "build_report"]
