"""A node's config classes as ROS 2 parameters, declared once, read back typed, checked.

``declare_spec(node, spec)`` declares one parameter per field of every config class of
the node's :class:`~rabbit_runtime.settings.NodeSpec`, with its type, description (unit
included) and range; an optional field with no value is declared statically typed and
unset, so ``-p``, a params file or ``ros2 param set`` can still set it. The values are
read back, coerced and the config objects built (their validation names the field).
``undeclared_overrides`` finds the ``-p`` / params-file names no node declared.
"""
from __future__ import annotations

import array
import sys
from typing import Any, Dict, Iterable, List, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

from rabbit_description.errors import ParameterError
from rabbit_runtime.settings import ROS_PARAMETERS, FieldSpec, NodeSpec, unknown_message

_TYPES = {"bool": Parameter.Type.BOOL, "int": Parameter.Type.INTEGER, "float": Parameter.Type.DOUBLE,
          "str": Parameter.Type.STRING, "float[]": Parameter.Type.DOUBLE_ARRAY,
          "int[]": Parameter.Type.INTEGER_ARRAY, "str[]": Parameter.Type.STRING_ARRAY}


_VALUE_FIELDS = {1: "bool_value", 2: "integer_value", 3: "double_value", 4: "string_value", 5: "byte_array_value",
                 6: "bool_array_value", 7: "integer_array_value", 8: "double_array_value", 9: "string_array_value"}


def parameter_value(pv) -> Any:
    """rcl_interfaces/ParameterValue as plain Python (arrays as lists, bytes as ints); None when not set.
    The one reader of parameter-service answers: ``rabbit param get`` and the recorder's ParameterQuery."""
    field = _VALUE_FIELDS.get(pv.type)
    if field is None:
        return None
    v = getattr(pv, field)
    if isinstance(v, (bool, int, float, str)):
        return v
    return [x[0] if isinstance(x, bytes) else x for x in (v.tolist() if hasattr(v, "tolist") else v)]


def descriptor(fs: FieldSpec) -> ParameterDescriptor:
    unit = f" [{fs.unit}]" if fs.unit not in ("-", "bool", "") else ""
    desc = ParameterDescriptor(name=fs.name, type=_TYPES[fs.kind].value, description=fs.doc + unit)
    if fs.kind == "float" and (fs.lo is not None or fs.hi is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(fs.lo if fs.lo is not None else -sys.float_info.max),
            to_value=float(fs.hi if fs.hi is not None else sys.float_info.max), step=0.0)]
    elif fs.kind == "int" and (fs.lo is not None or fs.hi is not None):
        desc.integer_range = [IntegerRange(from_value=int(fs.lo if fs.lo is not None else -2**63),
                                           to_value=int(fs.hi if fs.hi is not None else 2**63 - 1), step=1)]
    if fs.choices:
        desc.additional_constraints = "one of: " + ", ".join(str(c) for c in fs.choices)
    return desc


def _ros_value(fs: FieldSpec, value: Any) -> Any:
    if isinstance(value, tuple):
        return list(value)
    return value


def read_parameter(node, name: str) -> Any:
    """A declared parameter's value as plain Python (lists, not arrays); None when unset."""
    try:
        v = node.get_parameter(name).value
    except ParameterUninitializedException:
        return None
    if isinstance(v, array.array):
        v = v.tolist()
    return v


def declare_spec(node, spec: NodeSpec) -> Dict[type, Any]:
    """Declare every parameter of ``spec`` on ``node``; return {config class: config object}.

    Raises:
        ParameterError: a value of the wrong type or out of range; the message names the
            node and the parameter (and the range and unit).
    """
    values: Dict[str, Any] = {}
    where = f"node '{node.get_name()}'"
    for fs in spec.fields():
        desc = descriptor(fs)
        # unset, or an empty list (ROS cannot type an empty value): declared typed, with no value
        empty = fs.default is None or (isinstance(fs.default, (tuple, list)) and not fs.default)
        try:
            if empty:
                node.declare_parameter(fs.name, _TYPES[fs.kind], desc)
            else:
                node.declare_parameter(fs.name, _ros_value(fs, fs.default), desc)
        except Exception as exc:  # rclpy: InvalidParameterTypeException / InvalidParameterValueException
            raise ParameterError(f"{where}: parameter '{fs.name}' ({fs.kind}): {_first_line(exc)}") from None
        value = read_parameter(node, fs.name)
        if value is None and fs.default is not None:
            value = fs.default       # an empty list stays empty
        values[fs.name] = value
    return spec.build(values, where)


def _first_line(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__


def undeclared_overrides(node) -> List[str]:
    """Names given to this node by ``-p`` or a params file that it never declared."""
    given = getattr(node, "_parameter_overrides", {}) or {}
    return sorted(n for n in given if not node.has_parameter(n) and n not in ROS_PARAMETERS)


def check_overrides(nodes: Sequence[Any], specs: Iterable[NodeSpec] = ()) -> None:
    """Refuse a ``-p`` or params-file name no node of the process declared.

    Alone, a node must declare every name it was given. Composed, rclpy hands every node
    the process-wide overrides (``-p name:=v``) besides its own (``-p node:name:=v``): a
    name counts as known when any node of the process declares it.

    Raises:
        ParameterError: one line naming the node and the unknown parameter.
    """
    if not nodes:
        return
    declared = set()
    for n in nodes:
        declared.update(n._parameters.keys())
    for n in nodes:
        unknown = [u for u in undeclared_overrides(n) if len(nodes) == 1 or u not in declared]
        if unknown:
            raise ParameterError(unknown_message(n.get_name(), unknown, sorted(n._parameters.keys())))
