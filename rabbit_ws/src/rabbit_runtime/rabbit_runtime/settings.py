"""Declared, validated configuration: one field declaration from the CLI to the cores.

Every configurable thing of the project is a field of a frozen config dataclass declared
with :func:`setting`, which records its unit, valid range (or choices) and meaning. The
same declaration gives:

- the core's validation at construction (:func:`validate_config`), naming
  ``<Class>.<field>``, the unit and the range;
- the node's ROS parameter, with type, description and range (``rabbit_runtime.params``);
- the check of a value given on the command line or in a params file, before any
  process starts (:func:`check_node_parameters`, used by `rabbit walk --set`);
- the self-description of a node (:func:`describe_spec`).

This module never imports rclpy: cores and command-line tools use it.

"Unset" is a value: a field whose default is ``None`` (``optional=True``, e.g. "the
parameter file's torque limit") is declared as a statically typed ROS parameter with no
value, which ``-p name:=VALUE``, a params file or ``ros2 param set`` can set; reading it
back unset gives ``None`` again.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

from rabbit_description.errors import ParameterError

KINDS = ("bool", "int", "float", "str", "float[]", "int[]", "str[]")


def setting(default: Any, unit: str, doc: str, *, lo: Optional[float] = None, hi: Optional[float] = None,
            choices: Optional[Iterable[Any]] = None, integer: bool = False, length: Optional[int] = None,
            optional: bool = False, kind: Optional[str] = None) -> Any:
    """A config field with its unit, valid range [lo, hi] (or choices) and a one-line meaning.

    ``length`` makes the field a tuple of that many numbers, each checked against the range
    (``length=0``: any length); ``optional`` allows ``None`` (meaning "derive it", said in
    ``doc``); ``kind`` (one of :data:`KINDS`) is the parameter type when the default does not
    tell it (a ``None`` default); ``unit`` "bool" marks a switch.
    """
    if kind is not None and kind not in KINDS:
        raise ValueError(f"setting(): kind {kind!r} is not one of {KINDS}")
    meta = {"unit": unit, "doc": doc, "lo": lo, "hi": hi, "integer": integer, "length": length,
            "optional": optional, "choices": tuple(choices) if choices is not None else None, "kind": kind}
    return dataclasses.field(default=default, metadata=meta)


def _check_number(owner: str, name: str, x: Any, meta: dict) -> None:
    unit, lo, hi = meta["unit"], meta["lo"], meta["hi"]
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ParameterError(f"{owner}.{name} must be a number [{unit}], got {x!r}")
    if not math.isfinite(float(x)):
        raise ParameterError(f"{owner}.{name} must be finite [{unit}], got {x!r}")
    if meta["integer"] and float(x) != int(x):
        raise ParameterError(f"{owner}.{name} must be a whole number [{unit}], got {x!r}")
    if (lo is not None and x < lo) or (hi is not None and x > hi):
        raise ParameterError(f"{owner}.{name} = {x!r} [{unit}] is outside its valid range "
                             f"[{lo}, {hi}]: {meta['doc']}")


def validate_config(cfg: Any) -> None:
    """Check every declared field of the dataclass instance ``cfg``.

    Raises:
        ParameterError: a field is of the wrong type, not finite, outside its range or not
            one of its choices; the message names ``<Class>.<field>``, the unit and the range.
    """
    owner = type(cfg).__name__
    for f in dataclasses.fields(cfg):
        meta = dict(f.metadata)
        if "unit" not in meta:
            continue
        x = getattr(cfg, f.name)
        if x is None:
            if meta["optional"]:
                continue
            raise ParameterError(f"{owner}.{f.name} must be set: {meta['doc']}")
        if meta["choices"] is not None:
            if x not in meta["choices"]:
                raise ParameterError(f"{owner}.{f.name} = {x!r} is not one of {list(meta['choices'])}: {meta['doc']}")
            continue
        kind = field_kind(f)
        if kind == "bool":
            if not isinstance(x, bool):
                raise ParameterError(f"{owner}.{f.name} must be true or false, got {x!r}")
            continue
        if kind == "str":
            if not isinstance(x, str):
                raise ParameterError(f"{owner}.{f.name} must be a string, got {x!r}")
            continue
        if kind == "str[]":
            if not isinstance(x, (tuple, list)) or not all(isinstance(v, str) for v in x):
                raise ParameterError(f"{owner}.{f.name} must be a list of strings, got {x!r}")
            continue
        if kind in ("float[]", "int[]"):
            n = meta["length"]
            if not isinstance(x, (tuple, list)) or (n and len(x) != n):
                what = f"{n} numbers" if n else "a list of numbers"
                raise ParameterError(f"{owner}.{f.name} must be {what} [{meta['unit']}], got {x!r}")
            for i, xi in enumerate(x):
                _check_number(owner, f"{f.name}[{i}]", xi, meta)
            continue
        _check_number(owner, f.name, x, meta)


def field_kind(f: dataclasses.Field) -> str:
    """The parameter type of a declared field: from ``kind=``, else from its default."""
    meta = f.metadata
    if meta.get("kind"):
        return meta["kind"]
    default = f.default if f.default is not dataclasses.MISSING else None
    if meta.get("unit") == "bool" or isinstance(default, bool):
        return "bool"
    if meta.get("length") is not None or isinstance(default, (tuple, list)):
        seq = default if isinstance(default, (tuple, list)) else ()
        if seq and all(isinstance(v, str) for v in seq):
            return "str[]"
        if meta.get("integer") or (seq and all(isinstance(v, int) and not isinstance(v, bool) for v in seq)):
            return "int[]"
        return "float[]"
    if isinstance(default, str) or meta.get("choices") and all(isinstance(c, str) for c in meta["choices"]):
        return "str"
    if meta.get("integer") or (isinstance(default, int) and not isinstance(default, bool)):
        return "int"
    if isinstance(default, float):
        return "float"
    raise TypeError(f"setting {f.name!r}: cannot tell its type from default {default!r}; give kind=")


# ---- a node's parameters from its config classes -------------------------------------------
@dataclass(frozen=True)
class FieldSpec:
    """One node parameter, derived from one declared config field."""

    name: str                 # the ROS parameter name (prefix + field name)
    field: str                # the config field
    owner: type               # the config class
    kind: str                 # one of KINDS
    default: Any              # None: unset
    unit: str
    doc: str
    lo: Optional[float] = None
    hi: Optional[float] = None
    choices: Optional[Tuple[Any, ...]] = None
    length: Optional[int] = None
    optional: bool = False

    def range_text(self, sep: str = ", ", joiner: str = "|") -> str:
        """``, one of a|b`` or ``, in [lo, hi]`` (empty when unconstrained)."""
        if self.choices:
            return f"{sep}one of " + joiner.join(str(c) for c in self.choices)
        if self.lo is not None or self.hi is not None:
            return f"{sep}in [{self.lo}, {self.hi}]"
        return ""

    def unit_text(self) -> str:
        return f" [{self.unit}]" if self.unit not in ("-", "bool", "1", "") else ""

    def describe(self) -> str:
        """One line: type, unit, default, range, meaning (what `--help` prints)."""
        default = "unset" if self.default is None else format_value(self.default)
        return f"{self.name} ({self.kind}{self.unit_text()}, default {default}{self.range_text()}): {self.doc}"

    def coerce(self, value: Any, where: str = "") -> Any:
        """``value`` (from YAML, a ROS parameter or the CLI) as the field's Python value.

        Raises:
            ParameterError: wrong type (naming the parameter and ``where``); ranges are the
                config's validation, which runs when the config is built.
        """
        at = f"{where}: " if where else ""
        if value is None:
            if self.optional:
                return None
            raise ParameterError(f"{at}parameter '{self.name}' cannot be unset")
        k = self.kind
        ok = True
        if k == "bool":
            ok = isinstance(value, bool)
        elif k == "int":
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif k == "float":
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            value = float(value) if ok else value
        elif k == "str":
            ok = isinstance(value, str)
        else:
            ok = isinstance(value, (list, tuple))
            if ok:
                items = list(value)
                if k == "float[]":
                    ok = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items)
                    items = [float(v) for v in items] if ok else items
                elif k == "int[]":
                    ok = all(isinstance(v, int) and not isinstance(v, bool) for v in items)
                else:
                    ok = all(isinstance(v, str) for v in items)
                value = tuple(items)
        if not ok:
            raise ParameterError(f"{at}parameter '{self.name}' must be {k} [{self.unit}], got {value!r}")
        return value


def field_specs(cls: type, prefix: str = "") -> List[FieldSpec]:
    """The parameters of one config class: every declared, init field."""
    out = []
    defaults = cls()
    for f in dataclasses.fields(cls):
        if not f.init or "unit" not in f.metadata:
            continue
        m = f.metadata
        d = getattr(defaults, f.name)
        out.append(FieldSpec(prefix + f.name, f.name, cls, field_kind(f), tuple(d) if isinstance(d, list) else d,
                             m["unit"], m["doc"], m["lo"], m["hi"], m["choices"], m["length"], m["optional"]))
    return out


@dataclass(frozen=True)
class NodeSpec:
    """Every parameter of one node: its config classes (each with a parameter-name prefix).

    The node shell declares exactly these (``rabbit_runtime.params.declare_spec``); `rabbit
    walk` checks a params file or ``--set`` against them before it starts anything.
    """

    node: str
    configs: Tuple[Tuple[type, str], ...]   # (config class, prefix)

    def fields(self) -> List[FieldSpec]:
        out: List[FieldSpec] = []
        seen: Dict[str, type] = {}
        for cls, prefix in self.configs:
            for fs in field_specs(cls, prefix):
                if fs.name in seen:
                    raise TypeError(f"node {self.node!r}: parameter {fs.name!r} is declared by both "
                                    f"{seen[fs.name].__name__} and {cls.__name__}")
                seen[fs.name] = cls
                out.append(fs)
        return out

    def names(self) -> List[str]:
        return [fs.name for fs in self.fields()] + list(ROS_PARAMETERS)

    def build(self, values: Mapping[str, Any], where: str = "") -> Dict[type, Any]:
        """The config objects, from parameter values (missing = default); validation included.

        Raises:
            ParameterError: an unknown name, a wrong type, or the config's own validation.
        """
        fields = self.fields()
        by_name = {fs.name: fs for fs in fields}
        unknown = [k for k in values if k not in by_name and k not in ROS_PARAMETERS]
        if unknown:
            raise ParameterError(unknown_message(self.node, unknown, list(by_name), where))
        kwargs: Dict[type, Dict[str, Any]] = {cls: {} for cls, _ in self.configs}
        for name, value in values.items():
            if name in ROS_PARAMETERS:
                continue
            fs = by_name[name]
            kwargs[fs.owner][fs.field] = fs.coerce(value, where or f"node '{self.node}'")
        out = {}
        for cls, _ in self.configs:
            try:
                out[cls] = cls(**kwargs[cls])
            except ParameterError as exc:
                raise ParameterError(f"{where or 'node ' + repr(self.node)}: {exc}") from None
            except (ValueError, TypeError) as exc:
                raise ParameterError(f"{where or 'node ' + repr(self.node)}: {cls.__name__}: {exc}") from None
        return out


# Parameters rclpy itself declares on every node.
ROS_PARAMETERS = ("use_sim_time", "start_type_description_service")


def unknown_message(node: str, unknown: Sequence[str], known: Sequence[str], where: str = "") -> str:
    import difflib
    parts = []
    for name in unknown:
        close = difflib.get_close_matches(name, known, n=1)
        parts.append(f"'{name}'" + (f" (did you mean '{close[0]}'?)" if close else ""))
    at = f"{where}: " if where else ""
    return (f"{at}node '{node}' has no parameter {', '.join(parts)}; "
            f"`ros2 run <package> {node} --help` lists them")


def check_node_parameters(specs: Mapping[str, NodeSpec], params: Mapping[str, Mapping[str, Any]],
                          where: str = "") -> None:
    """Check a node-keyed parameter set (a params file's content) against the nodes' specs.

    Raises:
        ParameterError: one line naming the unknown node, the unknown parameter or the bad value.
    """
    for node, values in params.items():
        if node not in specs:
            raise ParameterError(f"{where + ': ' if where else ''}unknown node '{node}' "
                                 f"(nodes: {', '.join(sorted(specs))})")
        specs[node].build(values, where)


def describe_spec(spec: NodeSpec) -> str:
    """What a node accepts, one parameter a line (``--help``)."""
    lines = [f"node '{spec.node}' parameters (set with --ros-args -p NAME:=VALUE or --params-file FILE):"]
    lines += ["  " + fs.describe() for fs in spec.fields()]
    return "\n".join(lines)


def format_value(v: Any) -> str:
    """A value as YAML writes it (true/false, lists in brackets)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(format_value(x) for x in v) + "]"
    if isinstance(v, str):
        return v if v else "''"
    return str(v)


def values_of(cfg: Any, prefix: str = "") -> Dict[str, Any]:
    """The parameter values of a config object (what a node would declare), unset ones omitted."""
    out = {}
    for fs in field_specs(type(cfg), prefix):
        v = getattr(cfg, fs.field)
        if v is not None:
            out[fs.name] = list(v) if isinstance(v, tuple) else v
    return out


def describe_config(cls: type) -> list[dict]:
    """One dict per declared field (name, default, unit, lo, hi, choices, doc)."""
    return [{"name": fs.field, "default": fs.default, "unit": fs.unit, "lo": fs.lo, "hi": fs.hi,
             "choices": fs.choices, "doc": fs.doc} for fs in field_specs(cls)]


def example_params_yaml(spec: NodeSpec) -> str:
    """A node's params file with every parameter at its default, each with its type, unit, range and
    meaning as a comment; unset parameters are shown commented out (what `share/<pkg>/config/` holds)."""
    def scalar(v: Any) -> str:
        if isinstance(v, float) and not isinstance(v, bool):
            text = repr(v)
            if "e" in text and "." not in text.split("e")[0]:
                text = text.replace("e", ".0e", 1)     # YAML 1.1 reads 1e-10 as a string, 1.0e-10 as a float
            return text
        if isinstance(v, str):
            return "''" if v == "" else ('"' + v + '"' if any(c in v for c in ":#{}[],&*?|-<>=!%@`'\"") else v)
        return format_value(v)

    def value(v: Any) -> str:
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(scalar(x) for x in v) + "]"
        return scalar(v)

    lines = [f"# Every parameter of node '{spec.node}', at its default (generated from its setting() declarations;",
             "# `ros2 run <package> " + spec.node + " --help` prints the same). Use with --params-file FILE.",
             f"{spec.node}:", "  ros__parameters:"]
    for fs in spec.fields():
        lines.append(f"    # {fs.doc} ({fs.kind}{fs.unit_text()}{fs.range_text('; ', ', ')})")
        if fs.default is None:
            lines.append(f"    # {fs.name}:   (unset)")
        elif isinstance(fs.default, (tuple, list)) and not fs.default:
            lines.append(f"    # {fs.name}: []   (empty)")
        else:
            lines.append(f"    {fs.name}: {value(fs.default)}")
    return "\n".join(lines) + "\n"
