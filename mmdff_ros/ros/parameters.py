# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The node's ROS parameters: declared from config/tracker.yaml, read back as ``Params``.

``declare_all_parameters`` declares each entry (its comment and when a change applies in the
descriptor) after giving rcl's loosely typed overrides their default's type, and returns them
with the tuning constants (config/tuning.yaml, or ``tuning_file``); an override of a tuning
constant (a ROS parameter before issue 32) is refused with where it went
(``check_moved_overrides``). ``report_unknown_overrides`` names an override of any other
undeclared name, which rclpy ignores.
"""
from __future__ import annotations

import array
from typing import Any

from mmdff_ros.params import applies, load_params, ParamError, parameter_descriptions, Params, \
    ros_parameter_names, TUNING_FILE, tuning_names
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
    """Declare every entry of tracker.yaml (defaults from the yaml only), read them back."""
    defaults = load_params().flat()
    comments = parameter_descriptions()
    _type_rcl_overrides(node, defaults)  # the tuning constants' too: check_moved_overrides
    names = ros_parameter_names()
    for name in names:
        value, when = defaults[name], applies(name)
        descriptor = ParameterDescriptor(
            description=f'{comments.get(name, "")} ({WHEN[when]})',
            read_only=when == 'restart', dynamic_typing=isinstance(value, list) and not value)
        node.declare_parameter(name, value, descriptor)
    params = load_params({name: _plain(node.get_parameter(name).value) for name in names})
    check_moved_overrides(node, params)
    return params


def moved_message(name: str, tuning_file: str = '') -> str:
    """Tell a user who set tuning constant ``name`` as a ROS parameter what to do instead."""
    where = f'config/{TUNING_FILE}' + (f'; this node reads {tuning_file}' if tuning_file else '')
    return (f'{name} is no longer a ROS parameter: it moved to the tuning file ({where}); set it '
            'there (a copy of that file, or a file of just the entries you change) and pass '
            'tuning_file:=/path/to/your/tuning.yaml')


def check_moved_overrides(node: Node, params: Params) -> None:
    """
    Refuse an override of a tuning constant (ParamError: where it moved, what to do).

    One whose value equals the one in use (a copy of an older tracker.yaml) changes nothing: a
    warning says to remove it.
    """
    moved = set(tuning_names())
    given = {name: _plain(value.value) for name, value in
             getattr(node, '_parameter_overrides', {}).items() if name in moved}
    changed, same = [], []
    for name, value in sorted(given.items()):
        try:
            unchanged = params.with_overrides({name: value})[name] == params[name]
        except ParamError:  # another type: a change the user meant
            unchanged = False
        (same if unchanged else changed).append(name)
    if same:
        node.get_logger().warning(
            f'{", ".join(same)}: no longer ROS parameters (tuning constants, in '
            f'config/{TUNING_FILE}); the values given are the ones in use, so nothing changes: '
            'remove them from the parameters file')
    if changed:
        raise ParamError('\n'.join(moved_message(name, params.tuning_file) for name in changed))


def report_unknown_overrides(node: Node, problems: ProblemLog, inputs: list[str]) -> None:
    """
    Report overrides of undeclared names: rclpy ignores them silently, hiding a typo.

    Run once every interface exists. ``inputs``: the qos_overrides names of the inputs, which
    rclpy declares with the subscriptions, under input_qos auto only once publishers appear
    (any other qos_overrides name is unknown).
    """
    moved = set(tuning_names())  # check_moved_overrides reported them
    for name in sorted(getattr(node, '_parameter_overrides', {})):
        if not node.has_parameter(name) and name not in inputs and name not in moved:
            problems.report('parameters', 'unknown', f'{name!r} is not a parameter of this node '
                            '(see config/tracker.yaml; qos_overrides exist for the input '
                            'subscriptions only)', 'ignored')
