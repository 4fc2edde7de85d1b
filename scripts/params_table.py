# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Write docs/parameters.md: every parameter of config/tracker.yaml in one table.

``python scripts/params_table.py`` rewrites the page; test_params checks that it is current.
"""
from pathlib import Path

from mmdff_ros.params import applies, load_params, parameter_descriptions

PAGE = Path(__file__).resolve().parents[1] / 'docs' / 'parameters.md'
# mmdff_ros.params.applies -> the page's wording
CHANGE = {'restart': 'read-only', 'next init': 'next init', 'next frame': 'next frame'}
INTRO = """\
# Parameters

<!-- Generated from config/tracker.yaml by scripts/params_table.py: edit the yaml, not this. -->

All parameters, with their defaults and a comment each, are in
[`config/tracker.yaml`](../config/tracker.yaml), the one source of truth read by the node,
`evaluate` and the library alike. Pass a file with `--ros-args --params-file my.yaml` or single
values with `-p ccot.learning_rate:=0.01`.

While the node runs, `ros2 param set /tracker occlusion.occluder_threshold 0.4` (or
rqt_reconfigure) changes every parameter marked *next frame*: the value is checked (a bad one is
refused with the reason, e.g. "occlusion.min_valid_fraction is a fraction: it must lie in
[0, 1]") and handed to the tracker between two frames, keeping its state. *next init* ones
(C-COT's) apply when the tracker is next initialised (`~/init_roi`). The *read-only* ones shape
what start-up builds (transports, QoS, queues, worker thread, feature model and weights, the
score history) and need a restart; `ros2 param describe` says which is which.

"""


def params_table() -> str:
    docs = parameter_descriptions()
    rows = ['| parameter | default | change at run time | meaning |', '|---|---|---|---|']
    for name, value in load_params().flat().items():
        shown = ('`' + repr(value) + '`') if value != '' else "`''`"
        rows.append(f'| `{name}` | {shown} | {CHANGE[applies(name)]} | '
                    f'{docs.get(name, "").replace("|", "/")} |')
    return '\n'.join(rows)


def params_page() -> str:
    return INTRO + params_table() + '\n'


if __name__ == '__main__':
    PAGE.write_text(params_page())
    print(f'wrote {PAGE}')
