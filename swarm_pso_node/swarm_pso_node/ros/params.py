"""ROS parameter descriptors from the experiment schema (shared by every node).

A node parameter that is an experiment key takes its description, choices and range from
``learning.schema.PARAMETERS``, so ``ros2 param describe`` and the launcher agree.
"""
from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from ..learning.schema import PARAMETERS, Param


def integer_range(low: int, high: int) -> dict[str, Any]:
    return {'integer_range': [IntegerRange(from_value=int(low), to_value=int(high), step=1)]}


def float_range(low: float, high: float) -> dict[str, Any]:
    return {'floating_point_range': [FloatingPointRange(from_value=float(low),
                                                        to_value=float(high), step=0.0)]}


def descriptor_fields(p: Param) -> dict[str, Any]:
    """``ParameterDescriptor`` keyword arguments for a schema entry: description (with
    the choices) and its integer or floating-point range."""
    fields: dict[str, Any] = {'description': p.description + (
        f' (one of {", ".join(p.choices)})' if p.choices else '')}
    # A null default (an optional key) is a float, as Param.check reads it.
    kind = float if p.default is None else type(p.default)
    if p.low is not None and kind is int:
        fields.update(integer_range(p.low, p.high))
    elif p.low is not None and kind is float:
        fields.update(float_range(p.low, p.high))
    return fields


def declare_experiment(node: Any, sections: dict[str, tuple[str, ...] | None]) -> dict[str, Any]:
    """Declare the experiment keys of ``sections`` ({section: key names, None: all of it;
    '' is the top level}) as parameters of ``node``, named, described and ranged by the
    schema, and return their values as an experiment dict for ``experiment.validate``,
    which checks them (once; ROS itself enforces the ranges it was given). They are
    read_only: a node reads them once at start, so ``param set`` is refused with a
    reason instead of answering "successful" and changing nothing."""
    exp: dict[str, Any] = {}
    for section, names in sections.items():
        table = PARAMETERS[section]
        for name in names or table:
            p = table[name]
            full = f'{section}.{name}' if section else name
            descriptor = ParameterDescriptor(name=full, dynamic_typing=True, read_only=True,
                                             **descriptor_fields(p))
            value = node.declare_parameter(full, p.default, descriptor).value
            (exp if not section else exp.setdefault(section, {}))[name] = value
    return exp
