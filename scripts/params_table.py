# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Write docs/parameters.md: config/tracker.yaml's ROS parameters and config/tuning.yaml's constants.

``python scripts/params_table.py`` rewrites the page; test_params checks that it is current.
"""
from pathlib import Path

from mmdff_ros.params import applies, default_tuning_path, load_params, parameter_descriptions, \
    ros_parameter_names, tuning_names

PAGE = Path(__file__).resolve().parents[1] / 'docs' / 'parameters.md'
# mmdff_ros.params.applies -> the page's wording
CHANGE = {'restart': 'read-only', 'next init': 'next init', 'next frame': 'next frame'}
INTRO = """\
# Parameters

<!-- Generated from config/tracker.yaml and config/tuning.yaml by scripts/params_table.py:
edit the yaml files, not this. -->

Two files hold every default, read by the node, `evaluate` and the library alike
(`mmdff_ros.params.load_params` merges them):

- [`config/tracker.yaml`](../config/tracker.yaml): the **ROS parameters**, what a user of the
  node changes (topics and transport, QoS, the initial box, click, detector, TF, debug image,
  device and threads, a few tracker settings). `ros2 param list` shows exactly these. Pass a
  file with `--ros-args --params-file my.yaml` or single values with `-p slop:=0.03`.
- [`config/tuning.yaml`](../config/tuning.yaml): the tracker's **tuning constants** (C-COT's
  regularisation and learning constants, the occlusion model's thresholds, segmentation, people
  detector and feature internals), measured and not meant to change per robot;
  [tuning.md](tuning.md) says where each value comes from (and has the ROS parameters' longer
  notes). They are not ROS parameters: the node reads another file of them (same format, any
  subset of the keys; the rest keep these values) with
  `-p tuning_file:=/path/to/my_tuning.yaml`, and `evaluate --config my.yaml` takes keys of
  either file. A tuning constant given as a ROS parameter (a params file written for an
  older version) stops the node with a message saying where it went, unless its value is the one
  in use (then a warning says to remove it).

While the node runs, `ros2 param set /tracker segmentation.enabled false` (or rqt_reconfigure)
changes every parameter marked *next frame*: the value is checked (a bad one is refused with the
reason, e.g. "occlusion.depth_max must be >= 0") and handed to the tracker between two frames,
keeping its state. *next init* ones (C-COT's) apply when the tracker is next initialised
(`~/init_roi`). The *read-only* ones shape what start-up builds (transports, QoS, queues, worker
thread, feature model and weights, the tuning file) and need a restart; `ros2 param describe`
says which is which.

"""


def _shown(value) -> str:
    return ('`' + repr(value) + '`') if value != '' else "`''`"


def params_table() -> str:
    """Markdown table of the ROS parameters (config/tracker.yaml)."""
    docs, values = parameter_descriptions(), load_params().flat()
    rows = ['| parameter | default | change at run time | meaning |', '|---|---|---|---|']
    for name in ros_parameter_names():
        rows.append(f'| `{name}` | {_shown(values[name])} | {CHANGE[applies(name)]} | '
                    f'{docs.get(name, "").replace("|", "/")} |')
    return '\n'.join(rows)


def tuning_table() -> str:
    """Markdown table of the tuning constants (config/tuning.yaml)."""
    docs, values = parameter_descriptions(default_tuning_path()), load_params().flat()
    rows = ['| constant | value | meaning |', '|---|---|---|']
    for name in tuning_names():
        rows.append(f'| `{name}` | {_shown(values[name])} | '
                    f'{docs.get(name, "").replace("|", "/")} |')
    return '\n'.join(rows)


def params_page() -> str:
    """Return the whole page."""
    return (INTRO + '## ROS parameters (config/tracker.yaml)\n\n' + params_table()
            + '\n\n## Tuning constants (config/tuning.yaml)\n\n' + tuning_table() + '\n')


if __name__ == '__main__':
    PAGE.write_text(params_page())
    print(f'wrote {PAGE}')
