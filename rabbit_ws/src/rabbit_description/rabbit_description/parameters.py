"""RABBIT's physical parameters, loaded from the one parameter file with sources.

``load_parameters()`` reads ``config/rabbit_parameters.yaml`` (installed at
``share/rabbit_description/config/``), checks every field, and returns an immutable
:class:`RabbitParameters`. Everything else derives from it. ``perturbed()`` makes a
plant model different from the controller's (robustness studies: `rabbit study`).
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
    # Perturbed plants only: one leg's link differing from ``femur``/``tibia`` (which the URDF and
    # every controller model use for both legs): (("left_femur", Link), ...). Applied to the
    # plant's dynamics by rabbit_sim_bridge's Simulator (leg_link_overrides); empty = symmetric.
    leg_links: tuple = ()
    sources: Mapping[str, str] = field(default_factory=dict, compare=False, hash=False)
    origin: str = field(default="<built in code>", compare=False, hash=False)

    # ---- derived quantities -------------------------------------------------------
    @property
    def reflected_rotor_inertia_kgm2(self) -> float:
        """Rotor inertia seen at the joint, J_r N^2 (IJRR Table 1: 0.83 kg m^2)."""
        return self.rotor_inertia_kgm2 * self.gear_ratio**2

    @property
    def total_mass_kg(self) -> float:
        if self.leg_links:
            return self.torso.mass_kg + self.torso_extra_mass_kg + sum(link.mass_kg for _, link in self.leg_links)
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
        if not self.leg_links:  # a symmetric robot hashes as before the per-leg API existed
            values.pop("leg_links", None)
        text = json.dumps(values, sort_keys=True, default=float)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def perturbed(self, *, mass_scale: Mapping[str, float] | None = None,
                  inertia_scale: Mapping[str, float] | None = None,
                  torso_extra_mass_kg: float | None = None,
                  com_scale: Mapping[str, float] | None = None,
                  point_masses: tuple = (),
                  friction_scale: float = 1.0,
                  boom_pivot_shift_m: float = 0.0) -> "RabbitParameters":
        """A copy with link masses/inertias/CoM offsets scaled, point masses added, or a torso load.

        Scale keys: ``torso``, ``femur``, ``tibia`` (both legs) or one leg's link, ``left_femur``,
        ``right_tibia``, ...; a link's factors multiply (``femur`` 1.1 and ``left_femur`` 1.1 give
        1.21 on the left femur). ``com_scale`` scales the CoM's distance from the proximal joint
        (torso: above the hip). ``point_masses``: ((link, kg, at_m), ...) a point mass on a link
        at ``at_m`` from its proximal joint along it (torso: above the hip) -- merged into the
        link exactly (mass, CoM, parallel-axis inertia). ``friction_scale`` scales the gear
        friction (viscous and Coulomb, hips and knees); ``boom_pivot_shift_m`` moves the boom's
        pivot height. When the two legs end up different, ``femur``/``tibia`` keep the left
        leg's values and ``leg_links`` holds both legs' (see :meth:`leg_link`).
        """
        mass_scale = dict(mass_scale or {})
        inertia_scale = dict(inertia_scale or {})
        com_scale = dict(com_scale or {})
        for name in list(mass_scale) + list(inertia_scale) + list(com_scale) + [p[0] for p in point_masses]:
            if name not in ALL_LINKS:
                raise ParameterError(f"perturbed(): unknown link {name!r}; expected one of {', '.join(ALL_LINKS)}")
        links = {}
        for name in LEG_LINKS:
            base: Link = self.leg_link(name)
            kind = name.split("_")[1]
            m = mass_scale.get(kind, 1.0) * mass_scale.get(name, 1.0)
            i = inertia_scale.get(kind, 1.0) * inertia_scale.get(name, 1.0)
            c = com_scale.get(kind, 1.0) * com_scale.get(name, 1.0)
            links[name] = _scaled_link(base, m, i, c, [(kg, at) for n, kg, at in point_masses if n in (name, kind)],
                                       name)
        torso = _scaled_link(self.torso, mass_scale.get("torso", 1.0), inertia_scale.get("torso", 1.0),
                             com_scale.get("torso", 1.0), [(kg, at) for n, kg, at in point_masses if n == "torso"],
                             "torso")
        extra = self.torso_extra_mass_kg if torso_extra_mass_kg is None else torso_extra_mass_kg
        symmetric = links["left_femur"] == links["right_femur"] and links["left_tibia"] == links["right_tibia"]
        leg_links = () if symmetric else tuple((n, links[n]) for n in LEG_LINKS)
        fs = float(friction_scale)
        return dataclasses.replace(
            self, torso=torso, femur=links["left_femur"], tibia=links["left_tibia"], leg_links=leg_links,
            torso_extra_mass_kg=float(extra), hip_viscous_friction_nms=self.hip_viscous_friction_nms * fs,
            hip_coulomb_friction_nm=self.hip_coulomb_friction_nm * fs,
            knee_viscous_friction_nms=self.knee_viscous_friction_nms * fs,
            knee_coulomb_friction_nm=self.knee_coulomb_friction_nm * fs,
            boom_pivot_height_m=self.boom_pivot_height_m + float(boom_pivot_shift_m),
            origin=self.origin + " (perturbed)")

    def leg_link(self, name: str) -> Link:
        """One leg's link (``left_femur``, ``right_tibia``, ...): its override, else the symmetric one."""
        for n, link in self.leg_links:
            if n == name:
                return link
        return getattr(self, name.split("_")[1])


ALL_LINKS = ("torso", "femur", "tibia", "left_femur", "right_femur", "left_tibia", "right_tibia")
LEG_LINKS = ("left_femur", "right_femur", "left_tibia", "right_tibia")


def _scaled_link(link: Link, mass: float, inertia: float, com: float, points, name: str) -> Link:
    """``link`` with its mass, inertia and CoM offset scaled, then point masses (kg, at_m) merged in."""
    if mass == 1.0 and inertia == 1.0 and com == 1.0 and not points:
        return link
    for factor, what in ((mass, "mass"), (inertia, "inertia"), (com, "CoM")):
        if not (math.isfinite(factor) and factor > 0):
            raise ParameterError(f"perturbed(): {name} {what} scale must be a positive number, got {factor!r}")
    m, i, c = link.mass_kg * mass, link.inertia_kgm2 * inertia, link.com_offset_m * com
    for kg, at in points:
        if not (math.isfinite(kg) and kg >= 0 and math.isfinite(at) and 0 <= at <= link.length_m):
            raise ParameterError(f"perturbed(): point mass on {name}: {kg!r} kg at {at!r} m; the mass must be >= 0 "
                                 f"and the place on the link, within [0, {link.length_m}] m of its proximal joint")
        total = m + kg
        c_new = (m * c + kg * at) / total if total > 0 else c
        i = i + m * (c - c_new) ** 2 + kg * (at - c_new) ** 2
        m, c = total, c_new
    if c > link.length_m:
        raise ParameterError(f"perturbed(): {name}'s CoM ({c:.4g} m) would lie beyond the link ({link.length_m} m)")
    return dataclasses.replace(link, mass_kg=m, inertia_kgm2=i, com_offset_m=c)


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
