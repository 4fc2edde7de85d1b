# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The node's ROS parameters: declared from config/tracker.yaml, read back as ``Params``.

``declare_all_parameters`` declares each entry (its comment and when a change applies in the
descriptor) after giving rcl's loosely typed overrides their default's type;
``report_unknown_overrides`` names an override of an undeclared name, which rclpy ignores.
"""
from __future__ import annotations

import array
from typing import Any

from mmdff_ros.params import applies, load_params, parameter_descriptions, Params
from mmdff_ros.ros.diagnostics import ProblemLog
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

WHEN = {'restart': 'read-only: needs a restart', 'next init': 'writable at run time; applies '
        'at the next (re-)initialisation', 'next frame': 'writable at run time; applies from '
        'the next frame'}


def _plain(value: Any) -> Any:
    """Convert rclpy's array.array / tuple parameter values to the lists params expects."""
    return list(value) if isinstance(value, (array.array, tuple, list)) else value


def _type_rcl_overrides(node: Node, defaults: dict[str, Any]) -> None:
    """
    Give the overrides rcl's YAML parser typed loosely the type of their tracker.yaml default.

    rcl leaves an empty list (``[]``, from --params-file or ``-p``) untyped, so it would arrive
    unset, and reads ``35`` / ``[1, 2]`` as integers, which a float parameter refuses; the
    library takes both (``params._coerce``). rclpy applies overrides from this dict when
    declaring; every other mismatch is left to the declaration's and the params' checks.
    """
    overrides = getattr(node, '_parameter_overrides', {})
    for name, default in defaults.items():
        given = overrides.get(name)
        if given is None:
            continue
        kind = Parameter.Type.from_parameter_value(default)
        if given.type_ == Parameter.Type.NOT_SET and isinstance(default, list):
            overrides[name] = Parameter(name, kind, [])
        elif (kind, given.type_) in ((Parameter.Type.DOUBLE, Parameter.Type.INTEGER),
                                     (Parameter.Type.DOUBLE_ARRAY, Parameter.Type.INTEGER_ARRAY)):
            value = given.value
            overrides[name] = Parameter(name, kind, float(value) if kind == Parameter.Type.DOUBLE
                                        else [float(v) for v in value])


def declare_all_parameters(node: Node) -> Params:
    """Declare every entry of tracker.yaml (defaults from the yaml only) and read them back."""
    defaults = load_params().flat()
    comments = parameter_descriptions()
    _type_rcl_overrides(node, defaults)
    for name, value in defaults.items():
        when = applies(name)
        descriptor = ParameterDescriptor(
            description=f'{comments.get(name, "")} ({WHEN[when]})',
            read_only=when == 'restart', dynamic_typing=isinstance(value, list) and not value)
        node.declare_parameter(name, value, descriptor)
    return load_params({name: _plain(node.get_parameter(name).value) for name in defaults})


def report_unknown_overrides(node: Node, problems: ProblemLog, inputs: list[str]) -> None:
    """
    Report overrides of undeclared names: rclpy ignores them silently, hiding a typo.

    Run once every interface exists. ``inputs``: the qos_overrides names of the inputs, which
    rclpy declares with the subscriptions, under input_qos auto only once publishers appear
    (any other qos_overrides name is unknown).
    """
    for name in sorted(getattr(node, '_parameter_overrides', {})):
        if not node.has_parameter(name) and name not in inputs:
            problems.report('parameters', 'unknown', f'{name!r} is not a parameter of this node '
                            '(see config/tracker.yaml; qos_overrides exist for the input '
                            'subscriptions only)', 'ignored')
