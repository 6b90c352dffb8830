"""A gait: the Bézier coefficients of RABBIT's virtual constraints and their design figures.

Gait files are YAML (schema ``rabbit_gait/1``)::

    schema: rabbit_gait/1
    name: walk_0p75
    model_fingerprint: <RabbitParameters.fingerprint() of the model it was designed on>
    bezier_degree: 6
    theta_plus_rad: -0.2...        # theta at the start of a step (just after impact)
    theta_minus_rad: 0.2...        # theta at the end of a step (just before impact)
    alpha_rad:                      # 4 rows x (M+1): stance hip, stance knee, swing hip, swing knee
      stance_hip: [...]
      ...
    figures: {speed_mps: ..., step_length_m: ..., step_period_s: ..., delta_zero_sq: ...,
              cost_J: ..., peak_torque_nm: ..., min_normal_force_n: ..., max_friction_ratio: ...,
              sigma_minus: ..., exists: true, stable: true, ...}   # FIGURE_KEYS
    design: {speed_mps: ..., mu: ..., ...}   # optional: the DesignSpec the gait was designed to

``load_gait`` validates the file's structure and refuses a file designed on another
model; given ``model`` it also re-analyses the gait on that model and refuses it when
Z is not impact invariant, the swing foot is off the ground at theta_minus, or the
recorded figures differ from the re-analysis (``rabbit_control.hzd.analysis.verify_gait``).
``Gait.desired`` evaluates hd(theta) and its theta-derivatives, the controller's
per-cycle need.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional

import numpy as np
import yaml

from rabbit_control.errors import GaitError
from rabbit_control.hzd.bezier import bezier_all
from rabbit_control.hzd.outputs import OUTPUT_NAMES

SCHEMA = "rabbit_gait/1"
FIGURE_KEYS = ("speed_mps", "step_length_m", "step_period_s", "delta_zero_sq", "cost_J", "peak_torque_nm",
               "min_normal_force_n", "max_friction_ratio", "sigma_minus", "exists", "stable",
               "v_zero_minus", "v_zero_max", "min_theta_dot_rps", "min_mid_step_clearance_m",
               "min_knee_rad", "max_knee_rad", "impact_normal_impulse_ns", "impact_friction_ratio",
               "touchdown_velocity_z_mps", "liftoff_velocity_z_mps")


@dataclass(frozen=True)
class Gait:
    name: str
    alpha: np.ndarray          # (4, M+1) [rad]
    theta_plus: float          # [rad]
    theta_minus: float         # [rad]
    model_fingerprint: str
    figures: Mapping[str, Any] = field(default_factory=dict)
    source: str = "<in memory>"
    design: Mapping[str, Any] = field(default_factory=dict)  # the specification it was designed to

    @property
    def degree(self) -> int:
        return self.alpha.shape[1] - 1

    def s_of_theta(self, theta: float) -> float:
        return (theta - self.theta_plus) / (self.theta_minus - self.theta_plus)

    def desired(self, theta: float, *, clamp: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(hd, d hd/d theta, d^2 hd/d theta^2) at theta; s is clamped to [0, 1] unless told."""
        s = self.s_of_theta(theta)
        if clamp:
            s = min(max(s, 0.0), 1.0)
        b, db, ddb = bezier_all(self.alpha, s)
        dth = self.theta_minus - self.theta_plus
        return b, db / dth, ddb / (dth * dth)

    def to_dict(self) -> dict:
        doc = {
            "schema": SCHEMA,
            "name": self.name,
            "model_fingerprint": self.model_fingerprint,
            "bezier_degree": self.degree,
            "theta_plus_rad": float(self.theta_plus),
            "theta_minus_rad": float(self.theta_minus),
            "alpha_rad": {n: [float(x) for x in row] for n, row in zip(OUTPUT_NAMES, self.alpha)},
            "figures": {k: _plain(v) for k, v in self.figures.items()},
        }
        if self.design:
            doc["design"] = {k: _plain(v) for k, v in self.design.items()}
        return doc

    def save(self, path: str | Path) -> None:
        Path(path).write_text("# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.\n"
                              + yaml.safe_dump(self.to_dict(), sort_keys=False))


def _plain(v: Any) -> Any:
    """A YAML-safe plain value (numpy scalars and tuples converted)."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v)
    if isinstance(v, (tuple, list)):
        return [_plain(x) for x in v]
    return v


def gait_from_dict(doc: Any, where: str, *, expected_fingerprint: Optional[str]) -> Gait:
    if not isinstance(doc, Mapping):
        raise GaitError(f"{where}: a gait file must be a YAML mapping")
    if doc.get("schema") != SCHEMA:
        raise GaitError(f"{where}: field 'schema' must be '{SCHEMA}', got {doc.get('schema')!r}")
    for key in ("name", "model_fingerprint", "bezier_degree", "theta_plus_rad", "theta_minus_rad", "alpha_rad"):
        if key not in doc:
            raise GaitError(f"{where}: field '{key}' is missing")
    M = doc["bezier_degree"]
    if not isinstance(M, int) or M < 3:
        raise GaitError(f"{where}: field 'bezier_degree' must be an integer >= 3, got {M!r}")
    rows = []
    alpha_doc = doc["alpha_rad"]
    if not isinstance(alpha_doc, Mapping):
        raise GaitError(f"{where}: field 'alpha_rad' must map {OUTPUT_NAMES} to coefficient lists")
    for n in OUTPUT_NAMES:
        row = alpha_doc.get(n)
        if not isinstance(row, list) or len(row) != M + 1:
            raise GaitError(f"{where}: field 'alpha_rad.{n}' must be a list of {M + 1} numbers (degree {M})")
        try:
            r = [float(x) for x in row]
        except (TypeError, ValueError):
            raise GaitError(f"{where}: field 'alpha_rad.{n}' holds a non-number") from None
        if not all(math.isfinite(x) for x in r):
            raise GaitError(f"{where}: field 'alpha_rad.{n}' holds NaN or Inf")
        rows.append(r)
    try:
        tp, tm = float(doc["theta_plus_rad"]), float(doc["theta_minus_rad"])
    except (TypeError, ValueError):
        raise GaitError(f"{where}: fields 'theta_plus_rad' and 'theta_minus_rad' must be numbers") from None
    if not (math.isfinite(tp) and math.isfinite(tm)) or abs(tm - tp) < 1e-3:
        raise GaitError(f"{where}: theta_plus_rad ({tp}) and theta_minus_rad ({tm}) must be finite and distinct")
    fp = str(doc["model_fingerprint"])
    if expected_fingerprint is not None and fp != expected_fingerprint:
        raise GaitError(f"{where}: designed on a model with fingerprint {fp}, but this model's is "
                        f"{expected_fingerprint}; redesign it with `rabbit gait design` for this parameter file")
    figures = doc.get("figures", {}) or {}
    if not isinstance(figures, Mapping):
        raise GaitError(f"{where}: field 'figures' must be a mapping")
    design = doc.get("design", {}) or {}
    if not isinstance(design, Mapping):
        raise GaitError(f"{where}: field 'design' must be a mapping")
    return Gait(name=str(doc["name"]), alpha=np.array(rows), theta_plus=tp, theta_minus=tm,
                model_fingerprint=fp, figures=dict(figures), source=where, design=dict(design))


def load_gait(path: str | Path, *, expected_fingerprint: Optional[str] = None, model: Any = None) -> Gait:
    """Load and validate a gait file.

    Args:
        expected_fingerprint: refuse a file designed on a model with another fingerprint.
        model: a ``rabbit_description.model.RabbitModel``; the gait is then checked
            against it in full (fingerprint, impact invariance, feet on the ground at
            impact, figures equal to a re-analysis).
    Raises:
        GaitError: missing file, bad YAML, a missing or malformed field, a model
            fingerprint different from the expected one, or (with ``model``) a gait that
            fails the re-analysis; the message says which and why.
    """
    if model is not None:
        fp = model.params.fingerprint()
        if expected_fingerprint is not None and expected_fingerprint != fp:
            raise GaitError(f"load_gait: expected_fingerprint {expected_fingerprint} differs from the model's {fp}")
        expected_fingerprint = fp
    gait = _read_gait(path, expected_fingerprint)
    if model is not None:
        from rabbit_control.hzd.analysis import verify_gait  # the analysis imports this module
        verify_gait(gait, model)
    return gait


def _read_gait(path: str | Path, expected_fingerprint: Optional[str]) -> Gait:
    p = _checked_path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise GaitError(f"{p}: gait file not found") from None
    except IsADirectoryError:
        raise GaitError(f"{p}: is a directory, not a gait file") from None
    except UnicodeDecodeError as exc:
        raise GaitError(f"{p}: not a text file ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise GaitError(f"{p}: gait file cannot be read ({exc.strerror or exc})") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{p}:{mark.line + 1}" if mark is not None else str(p)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise GaitError(f"{where}: not valid YAML ({problem})") from None
    return gait_from_dict(doc, str(p), expected_fingerprint=expected_fingerprint)


_MAX_GAIT_ARG = 4096


def _checked_path(name_or_path: str | Path) -> Path:
    """A gait name or path as a Path, or GaitError (one line) for what no file system call should see."""
    text = str(name_or_path)
    shown = text if len(text) <= 80 else text[:77] + "..."
    if not text.strip():
        raise GaitError("gait: the name or path is empty; give a gait of the library (e.g. walk_0p75) or a gait file")
    if "\x00" in text:
        raise GaitError(f"gait {shown!r}: contains a NUL character")
    if len(text) > _MAX_GAIT_ARG:
        raise GaitError(f"gait {shown!r}: {len(text)} characters, longer than any path ({_MAX_GAIT_ARG})")
    return Path(text)


def _is_dir(p: Path) -> bool:
    try:
        return p.is_dir()
    except (OSError, ValueError):
        return False


def _exists(p: Path) -> bool:
    try:
        return p.exists()
    except (OSError, ValueError):   # e.g. a name too long for the file system
        return False


def gait_library_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "gaits"


def library_gait_path(name_or_path: str) -> Path:
    """A shipped gait by name (``walk_0p75``) or a path to a gait file.

    Raises:
        GaitError: an empty name, a directory, a name of no shipped gait (one line each).
    """
    p = _checked_path(name_or_path)
    if _is_dir(p):
        raise GaitError(f"{p}: is a directory, not a gait file (give a gait name or a .yaml file)")
    if p.suffix in (".yaml", ".yml") or _exists(p):
        return p
    if "/" in str(name_or_path) or len(str(name_or_path)) > 255:
        raise GaitError(f"{str(p)[:80]!s}: gait file not found (and not a name of the library {gait_library_dir()})")
    cand = gait_library_dir() / f"{name_or_path}.yaml"
    if not _exists(cand) or _is_dir(cand):
        names = sorted(x.stem for x in gait_library_dir().glob("*.yaml"))
        raise GaitError(f"no gait named {name_or_path!r} in the library {gait_library_dir()} "
                        f"(have: {', '.join(names) or 'none'})")
    return cand
