# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Parameters: the defaults live in ``config/tracker.yaml`` and ``config/tuning.yaml`` only.

tracker.yaml holds what a user of the node changes (each entry a ROS parameter), tuning.yaml the
tracker's tuning constants (not ROS parameters; ``tuning_file`` names another file of them). The
node, the evaluator, the benchmarks and the library all call :func:`load_params`, which merges
the two, so a default changed in either changes everywhere. Overrides are flat dotted names
(``ccot.learning_rate``) of either file.
"""
from __future__ import annotations

from fnmatch import fnmatchcase
import math
from pathlib import Path
import re
import sys
from typing import Any, Iterator, Mapping

import yaml

PACKAGE = 'mmdff_ros'
TUNING_FILE = 'tuning.yaml'


class ParamError(ValueError):
    """An unknown parameter name or a value of the wrong type."""


# When a changed value takes effect in the running node (fnmatch patterns; first match wins).
# RESTART: what start-up builds from it (subscriptions, transports, QoS, the worker thread, the
# feature model and its weights, the score history's length; the start-up box, ~/init_roi
# gives one at run time) cannot change later, so ROS declares these read-only. NEXT_INIT:
# C-COT is built from ccot.* at each (re-)initialisation. Every other parameter applies from the
# next frame.
RESTART = ('image_transport', 'depth_image_transport', 'input_qos', 'queue_size',
           'initial_bbox', 'catch_up_frames', 'frame_policy', 'backlog_frames',
           'worker_niceness', 'device', 'num_threads', 'tuning_file',
           'features.*',
           'click.point_topic',
           'occlusion.score_window')
NEXT_INIT = ('ccot.*',)
# Numbers that may be negative; every other number must be >= 0 (finite).
SIGNED = ('ccot.interpolation_bicubic_a', 'features.hha_gravity_prior_pitch')


def applies(name: str) -> str:
    """When a new value of parameter ``name`` takes effect: restart, next init or next frame."""
    if any(fnmatchcase(name, pattern) for pattern in RESTART):
        return 'restart'
    if any(fnmatchcase(name, pattern) for pattern in NEXT_INIT):
        return 'next init'
    return 'next frame'


def check_ranges(params: 'Params') -> None:
    """
    Reject values no component can use (ParamError naming the parameter).

    Numbers must be finite and >= 0 (except SIGNED); fractions, smoothing weights and the
    learning rate lie in [0, 1]; ratios, spacings and factors that divide must be > 0.
    """
    for name, value in params.flat().items():
        values = value if isinstance(value, list) else [value]
        for v in values:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                continue
            if not math.isfinite(v):
                raise ParamError(f'{name} must be finite, got {v!r}')
            if v < 0 and name not in SIGNED:
                raise ParamError(f'{name} must be >= 0, got {v!r}')
            leaf = name.rsplit('.', 1)[-1]
            if (leaf.endswith(('_fraction', 'smoothing')) or leaf == 'learning_rate') and v > 1:
                raise ParamError(f'{name} is a fraction: it must lie in [0, 1], got {v!r}')
            if leaf in ('tile_spacing', 'scale_step', 'min_factor', 'max_factor') and v <= 0:
                raise ParamError(f'{name} must be > 0, got {v!r}')
    scale = params.flat()
    if scale.get('depth_scale.min_factor', 0) > scale.get('depth_scale.max_factor', math.inf):
        raise ParamError('depth_scale.min_factor must not exceed depth_scale.max_factor')


def config_path(name: str) -> Path:
    """
    Locate a file of config/ (tracker.yaml, fastdds_large_frames.xml).

    Source tree / editable install, then a pip install's share/ folder, then colcon's.
    """
    here = Path(__file__).resolve().parent
    candidates = [here.parent / 'config' / name,
                  Path(sys.prefix) / 'share' / PACKAGE / 'config' / name]
    try:  # colcon install: <prefix>/share/mmdff_ros/config
        from ament_index_python.packages import get_package_share_directory
        candidates.append(Path(get_package_share_directory(PACKAGE)) / 'config' / name)
    except Exception:  # ament index absent or package not registered: other candidates remain
        pass
    for path in candidates:
        if path.is_file():
            return path
    raise FileNotFoundError(f'config/{name} not found; looked in: '
                            + ', '.join(str(c) for c in candidates))


def default_config_path() -> Path:
    """Locate tracker.yaml (:func:`config_path`)."""
    return config_path('tracker.yaml')


def default_tuning_path() -> Path:
    """Locate tuning.yaml (:func:`config_path`)."""
    return config_path(TUNING_FILE)


def _flatten(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            flat.update(_flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


class _RclLikeLoader(yaml.SafeLoader):
    """PyYAML's safe loader, which also reads ``1e-7`` as a float, as rcl's parser does."""


# YAML 1.1 (PyYAML) wants a dot in the mantissa (1.0e-7); 1e-7 would load as a string here but
# as a double in the node.
_RclLikeLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float', re.compile(r'^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][-+]?[0-9]+$'),
    list('-+0123456789.'))


def read_params_file(path: str | Path) -> dict[str, Any]:
    """
    Flat dotted parameters from a YAML file.

    Accepts the ROS form (``<node or /**>: ros__parameters: {...}``; all sections are merged in
    file order) or a plain nested mapping of the same keys.
    """
    path = Path(path)
    try:
        doc = yaml.load(path.read_text(), Loader=_RclLikeLoader)
    except (OSError, yaml.YAMLError) as exc:
        raise ParamError(f'cannot read parameters file {path}: {exc}') from exc
    if doc is None:
        return {}
    if not isinstance(doc, Mapping):
        raise ParamError(f'{path}: expected a mapping at the top level')
    sections = [v['ros__parameters'] for v in doc.values()
                if isinstance(v, Mapping) and 'ros__parameters' in v]
    if not sections:
        sections = [doc]
    flat: dict[str, Any] = {}
    for section in sections:
        flat.update(_flatten(section or {}))
    return flat


_YAML_ENTRY = re.compile(r'^(\s*)([A-Za-z_]\w*):\s*([^#]*?)\s*(?:#\s*(.*))?$')


def parameter_descriptions(path: str | Path | None = None) -> dict[str, str]:
    """``{dotted name: trailing comment}`` of tracker.yaml (ROS descriptors, the docs' table)."""
    comments, sections = {}, []  # sections: (indent, key) of the enclosing mappings
    for line in Path(path or default_config_path()).read_text().splitlines():
        m = _YAML_ENTRY.match(line)
        if not m:
            continue
        indent, key, value, comment = len(m.group(1)), m.group(2), m.group(3), m.group(4)
        while sections and sections[-1][0] >= indent:
            sections.pop()
        if not value:
            sections.append((indent, key))
        elif comment:
            names = [k for _, k in sections if k != 'ros__parameters'] + [key]
            comments['.'.join(names)] = comment
    return comments


def _coerce(name: str, default: Any, value: Any) -> Any:
    """Check an override against the default's type (ints are accepted for floats)."""
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
    elif isinstance(default, int):
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif isinstance(default, float):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif isinstance(default, str):
        if isinstance(value, str):
            return value
    elif isinstance(default, list):
        if isinstance(value, (list, tuple)):
            value = list(value)
            if default:
                return [_coerce(f'{name}[{i}]', default[0], v) for i, v in enumerate(value)]
            return value
    raise ParamError(f'parameter {name}: expected {type(default).__name__} like {default!r}, '
                     f'got {value!r}')


class Params:
    """Read-only nested view: ``params.ccot.learning_rate``; ``params['ccot.learning_rate']``."""

    def __init__(self, flat: Mapping[str, Any], prefix: str = ''):
        self._flat = dict(flat)
        self._prefix = prefix

    def __getattr__(self, key: str) -> Any:
        if key.startswith('_'):
            raise AttributeError(key)
        name = self._prefix + key
        if name in self._flat:
            return self._flat[name]
        sub = name + '.'
        if any(k.startswith(sub) for k in self._flat):
            return Params(self._flat, sub)
        raise AttributeError(f'no parameter {name!r}')

    def __getitem__(self, name: str) -> Any:
        try:
            return self._flat[self._prefix + name]
        except KeyError:
            raise ParamError(f'no parameter {self._prefix + name!r}') from None

    def __iter__(self) -> Iterator[str]:
        return iter(self.flat())

    def flat(self) -> dict[str, Any]:
        """Return the parameters below this view as ``{dotted name: value}`` (relative names)."""
        n = len(self._prefix)
        return {k[n:]: v for k, v in self._flat.items() if k.startswith(self._prefix)}

    def with_overrides(self, overrides: Mapping[str, Any] | None) -> 'Params':
        """Return a copy with ``overrides`` applied (unknown names, wrong types: ParamError)."""
        if self._prefix:
            raise ParamError('overrides apply to the root parameters only')
        flat = dict(self._flat)
        for name, value in (overrides or {}).items():
            if name not in flat:
                raise ParamError(f'unknown parameter {name!r}')
            flat[name] = _coerce(name, flat[name], value)
        return Params(flat)

    def __repr__(self) -> str:
        return f'Params({self.flat()!r})'


def ros_parameter_names() -> list[str]:
    """Names of tracker.yaml's entries: the ROS parameters the node declares."""
    return list(read_params_file(default_config_path()))


def tuning_names() -> list[str]:
    """Names of the installed tuning file's entries: the tuning constants, not ROS parameters."""
    return list(read_params_file(default_tuning_path()))


def _tuning_file_path(name: str) -> Path:
    """Return ``tuning_file`` as given (absolute or from the working directory), else config/'s."""
    path = Path(name).expanduser()
    if path.is_file() or path.is_absolute():
        return path
    try:
        return config_path(name)
    except FileNotFoundError:
        raise ParamError(f'tuning_file {name!r}: no such file (nor in the installed config/)') \
            from None


def with_tuning_file(params: 'Params', name: str, ros_names) -> 'Params':
    """``params`` with tuning file ``name``'s entries (ParamError naming the file on a bad one)."""
    if not isinstance(name, str):
        raise ParamError(f'tuning_file must be a path (a string), got {name!r}')
    path = _tuning_file_path(name)
    values = read_params_file(path)
    misplaced = sorted(set(values) & set(ros_names))
    if misplaced:
        raise ParamError(f'tuning_file {path}: {", ".join(misplaced)} '
                         f'{"is a ROS parameter" if len(misplaced) == 1 else "are ROS parameters"}'
                         ' (config/tracker.yaml): set it in the parameters file instead')
    try:
        return params.with_overrides(values)
    except ParamError as exc:
        raise ParamError(f'tuning_file {path}: {exc}') from None


def load_params(overrides: Mapping[str, Any] | None = None,
                path: str | Path | None = None) -> Params:
    """
    Defaults from tracker.yaml (or ``path``) and tuning.yaml, then ``overrides`` (flat names).

    A ``tuning_file`` (in ``overrides``, else the default's) is read over tuning.yaml first:
    its entries, any subset of tuning.yaml's, replace those defaults; ``overrides`` win over both.
    """
    ros = read_params_file(path or default_config_path())
    tuning = read_params_file(default_tuning_path())
    both = sorted(set(ros) & set(tuning))
    if both:
        raise ParamError(f'{", ".join(both)}: in both tracker.yaml and {TUNING_FILE}')
    params = Params({**ros, **tuning})
    tuning_file = (overrides or {}).get('tuning_file', ros.get('tuning_file', ''))
    if tuning_file:
        params = with_tuning_file(params, tuning_file, ros)
    return params.with_overrides(overrides)


def params_or_default(params: Params | None) -> Params:
    """``params``, or the defaults (:func:`load_params`) when it is None (``params=None`` APIs)."""
    return load_params() if params is None else params
