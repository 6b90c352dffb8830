"""RABBIT's physical parameters, loaded from the one parameter file with sources.

``load_parameters()`` reads ``config/rabbit_parameters.yaml`` (installed at
``share/rabbit_description/config/``), checks every field, and returns an immutable
:class:`RabbitParameters`. Everything else derives from it. ``perturbed()`` makes a
plant model different from the controller's (robustness studies, DESIGN §8).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from rabbit_description.errors import ParameterError

SCHEMA = "rabbit_parameters/1"


@dataclass(frozen=True)
class Link:
    """One rigid link; lengths in m, mass in kg, inertia about the link's CoM in kg m^2."""

    length_m: float
    mass_kg: float
    inertia_kgm2: float
    com_offset_m: float  # from the proximal joint along the link (torso: above the hip)


@dataclass(frozen=True)
class RabbitParameters:
    torso: Link
    femur: Link
    tibia: Link
    gear_ratio: float
    rotor_inertia_kgm2: float  # motor side
    torque_limit_nm: float
    hip_viscous_friction_nms: float
    hip_coulomb_friction_nm: float
    knee_viscous_friction_nms: float
    knee_coulomb_friction_nm: float
    hip_min_rad: float
    hip_max_rad: float
    knee_min_rad: float
    knee_max_rad: float
    sample_period_s: float
    joint_encoder_counts_per_rev: int
    motor_encoder_counts_per_rev: int
    torso_encoder_counts_per_rev: int
    boom_encoder_counts_per_rev: int
    boom_radius_m: float
    boom_pivot_height_m: float
    friction_coefficient: float
    gravity_mps2: float
    torso_extra_mass_kg: float = 0.0  # a load on the torso at its CoM (seed: +10 kg test)
    sources: Mapping[str, str] = field(default_factory=dict, compare=False, hash=False)
    origin: str = field(default="<built in code>", compare=False, hash=False)

    # ---- derived quantities -------------------------------------------------------
    @property
    def reflected_rotor_inertia_kgm2(self) -> float:
        """Rotor inertia seen at the joint, J_r N^2 (IJRR Table 1: 0.83 kg m^2)."""
        return self.rotor_inertia_kgm2 * self.gear_ratio**2

    @property
    def total_mass_kg(self) -> float:
        return self.torso.mass_kg + self.torso_extra_mass_kg + 2 * (self.femur.mass_kg + self.tibia.mass_kg)

    @property
    def leg_length_m(self) -> float:
        return self.femur.length_m + self.tibia.length_m

    @property
    def viscous_friction_nms(self) -> tuple[float, float, float, float]:
        """Per actuated joint, in the URDF order (left_hip, left_knee, right_hip, right_knee)."""
        h, k = self.hip_viscous_friction_nms, self.knee_viscous_friction_nms
        return (h, k, h, k)

    @property
    def coulomb_friction_nm(self) -> tuple[float, float, float, float]:
        h, k = self.hip_coulomb_friction_nm, self.knee_coulomb_friction_nm
        return (h, k, h, k)

    def fingerprint(self) -> str:
        """A short hash of every physical value; gait files record the one they were designed on."""
        values = {k: v for k, v in dataclasses.asdict(self).items() if k not in ("sources", "origin")}
        text = json.dumps(values, sort_keys=True, default=float)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def perturbed(self, *, mass_scale: Mapping[str, float] | None = None,
                  inertia_scale: Mapping[str, float] | None = None,
                  torso_extra_mass_kg: float | None = None) -> "RabbitParameters":
        """A copy with link masses/inertias scaled, e.g. ``{"torso": 1.2}``, or a torso load."""
        mass_scale = dict(mass_scale or {})
        inertia_scale = dict(inertia_scale or {})
        for name in list(mass_scale) + list(inertia_scale):
            if name not in ("torso", "femur", "tibia"):
                raise ParameterError(f"perturbed(): unknown link {name!r}; expected torso, femur or tibia")
        links = {}
        for name in ("torso", "femur", "tibia"):
            link: Link = getattr(self, name)
            links[name] = dataclasses.replace(
                link,
                mass_kg=link.mass_kg * mass_scale.get(name, 1.0),
                inertia_kgm2=link.inertia_kgm2 * inertia_scale.get(name, 1.0),
            )
        extra = self.torso_extra_mass_kg if torso_extra_mass_kg is None else torso_extra_mass_kg
        return dataclasses.replace(self, torso_extra_mass_kg=float(extra), origin=self.origin + " (perturbed)", **links)


def default_parameter_file() -> Path:
    """The installed parameter file, or the source tree's when not installed."""
    try:
        from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
        try:
            share = Path(get_package_share_directory("rabbit_description"))
            candidate = share / "config" / "rabbit_parameters.yaml"
            if candidate.is_file():
                return candidate
        except (PackageNotFoundError, OSError):  # not installed, or no AMENT_PREFIX_PATH
            pass
    except ImportError:  # pragma: no cover - ament_index is part of the environment
        pass
    return Path(__file__).resolve().parent.parent / "config" / "rabbit_parameters.yaml"


_LINK_FIELDS = {
    "torso": ("length_m", "mass_kg", "inertia_kgm2", "com_from_hip_m"),
    "femur": ("length_m", "mass_kg", "inertia_kgm2", "com_from_proximal_m"),
    "tibia": ("length_m", "mass_kg", "inertia_kgm2", "com_from_proximal_m"),
}
_SCALAR_FIELDS = {
    "actuators": ("gear_ratio", "rotor_inertia_kgm2", "torque_limit_nm", "hip_viscous_friction_nms",
                  "hip_coulomb_friction_nm", "knee_viscous_friction_nms", "knee_coulomb_friction_nm"),
    "joint_limits": ("hip_min_rad", "hip_max_rad", "knee_min_rad", "knee_max_rad"),
    "sensors": ("sample_period_s", "joint_encoder_counts_per_rev", "motor_encoder_counts_per_rev",
                "torso_encoder_counts_per_rev", "boom_encoder_counts_per_rev", "boom_radius_m",
                "boom_pivot_height_m"),
    "ground": ("friction_coefficient", "gravity_mps2"),
}
_INTEGER_FIELDS = {"joint_encoder_counts_per_rev", "motor_encoder_counts_per_rev",
                   "torso_encoder_counts_per_rev", "boom_encoder_counts_per_rev"}
# Fields that may be zero or negative; every other number must be strictly positive.
_SIGNED_FIELDS = {"hip_min_rad", "hip_max_rad", "knee_min_rad", "knee_max_rad",
                  "hip_viscous_friction_nms", "hip_coulomb_friction_nm",
                  "knee_viscous_friction_nms", "knee_coulomb_friction_nm"}


def _entry(doc: Mapping[str, Any], section: str, name: str, where: str, prefix: str = "") -> tuple[float, str]:
    sec = doc.get(section)
    section = prefix + section
    if not isinstance(sec, Mapping):
        raise ParameterError(f"{where}: section '{section}' is missing or not a mapping")
    if name not in sec:
        raise ParameterError(f"{where}: field '{section}.{name}' is missing")
    item = sec[name]
    if not isinstance(item, Mapping) or "value" not in item or "source" not in item:
        raise ParameterError(f"{where}: field '{section}.{name}' must be {{value: ..., source: \"...\"}}, got {item!r}")
    value, source = item["value"], item["source"]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{where}: field '{section}.{name}.value' must be a number, got {value!r}")
    if not math.isfinite(float(value)):
        raise ParameterError(f"{where}: field '{section}.{name}.value' is not finite ({value!r})")
    if name not in _SIGNED_FIELDS and float(value) <= 0.0:
        raise ParameterError(f"{where}: field '{section}.{name}.value' must be positive, got {value!r}")
    if "friction" in name and float(value) < 0.0:
        raise ParameterError(f"{where}: field '{section}.{name}.value' must not be negative, got {value!r}")
    if name in _INTEGER_FIELDS and float(value) != int(value):
        raise ParameterError(f"{where}: field '{section}.{name}.value' must be a whole number of counts, got {value!r}")
    if not isinstance(source, str) or not source.strip():
        raise ParameterError(f"{where}: field '{section}.{name}.source' must name where the value comes from")
    return float(value), source


def parameters_from_dict(doc: Any, where: str = "<dict>") -> RabbitParameters:
    """Validate a parsed parameter document; errors name ``where`` and the field."""
    if not isinstance(doc, Mapping):
        raise ParameterError(f"{where}: the parameter file must be a YAML mapping, got {type(doc).__name__}")
    if doc.get("schema") != SCHEMA:
        raise ParameterError(f"{where}: field 'schema' must be '{SCHEMA}', got {doc.get('schema')!r}")
    sources: dict[str, str] = {}
    links = {}
    link_doc = doc.get("links")
    if not isinstance(link_doc, Mapping):
        raise ParameterError(f"{where}: section 'links' is missing or not a mapping")
    for link_name, names in _LINK_FIELDS.items():
        vals = []
        for n in names:
            v, s = _entry(link_doc, link_name, n, where, prefix="links.")
            sources[f"links.{link_name}.{n}"] = s
            vals.append(v)
        links[link_name] = Link(*vals)
        if links[link_name].com_offset_m > links[link_name].length_m:
            raise ParameterError(f"{where}: field 'links.{link_name}.{names[3]}' ({vals[3]} m) lies beyond the link's "
                                 f"length ({vals[0]} m)")
    scalars: dict[str, Any] = {}
    for section, names in _SCALAR_FIELDS.items():
        for n in names:
            v, s = _entry(doc, section, n, where)
            scalars[n] = int(v) if n in _INTEGER_FIELDS else v
            sources[f"{section}.{n}"] = s
    for lo, hi in (("hip_min_rad", "hip_max_rad"), ("knee_min_rad", "knee_max_rad")):
        if scalars[lo] >= scalars[hi]:
            raise ParameterError(f"{where}: field 'joint_limits.{lo}' ({scalars[lo]}) must be below "
                                 f"'joint_limits.{hi}' ({scalars[hi]})")
    return RabbitParameters(**links, **scalars, sources=sources, origin=where)


def load_parameters(path: str | os.PathLike[str] | None = None) -> RabbitParameters:
    """Load and validate the parameter file (default: the installed one).

    Raises:
        ParameterError: the file is missing, is not YAML, or a field is missing or invalid;
            the message names the file and the field.
    """
    p = Path(path) if path is not None else default_parameter_file()
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise ParameterError(f"{p}: parameter file not found") from None
    except OSError as exc:
        raise ParameterError(f"{p}: cannot read the parameter file ({exc.strerror})") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise ParameterError(f"{p}: not valid YAML{at}: {getattr(exc, 'problem', exc)}") from None
    return parameters_from_dict(doc, str(p))
