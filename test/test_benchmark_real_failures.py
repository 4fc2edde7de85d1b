# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The pure parts of scripts/benchmark_real_failures.py: seeds, regrouping, the verdicts."""
import argparse
import importlib.util
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location(
    'benchmark_real_failures',
    Path(__file__).resolve().parents[1] / 'scripts' / 'benchmark_real_failures.py')
bench = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(bench)


def _summary(rates: dict) -> dict:
    return {'sequences': {name: {'success_rate': sr, 'auc': auc}
                          for name, (sr, auc) in rates.items()}}


def test_seed_lists_and_folder_names():
    assert bench.seed_list('0-3') == [0, 1, 2, 3]
    assert bench.seed_list('0,2,5-6') == [0, 2, 5, 6]
    assert bench.seed_list('7') == [7]
    for bad in ('', 'a', '-1', '2-x'):
        with pytest.raises(argparse.ArgumentTypeError):
            bench.seed_list(bad)
    # prepare_generated names seed 0 by the scene alone
    assert bench.scene_of('people_near_camera') == ('people_near_camera', 0)
    assert bench.scene_of('table_top_seed12') == ('table_top', 12)


def test_verdicts_follow_every_seed_and_the_mean():
    default = _summary({'table_top': (1.0, 0.90), 'table_top_seed1': (1.0, 0.80),
                        'people_near_camera': (0.95, 0.8),
                        'people_near_camera_seed1': (0.05, 0.1)})
    off = _summary({'table_top': (1.0, 0.90), 'table_top_seed1': (1.0, 0.81),
                    'people_near_camera': (0.05, 0.1), 'people_near_camera_seed1': (0.05, 0.1)})
    csrt = _summary({'table_top': (1.0, 0.9), 'table_top_seed1': (1.0, 0.9),
                     'people_near_camera': (0.05, 0.1), 'people_near_camera_seed1': (0.10, 0.1)})
    table = bench.per_scene({'default': default, 'segmentation off': off, 'CSRT': csrt})
    assert table['table_top'][1] == {'default': (1.0, 0.80), 'segmentation off': (1.0, 0.81),
                                     'CSRT': (1.0, 0.9)}
    lines = bench.criteria(table)
    # one seed 0.01 AUC below segmentation off fails the rigid scene
    assert lines[0].startswith('table_top: ')
    assert lines[0].endswith('NO, seed 1 (100.0/80.0 < 100.0/81.0)')
    # mean SR (0.95 + 0.05) / 2 = 50 % < 80 %; CSRT 7.5 %, so 50 >= 27.5
    assert lines[1] == ('people_near_camera: mean SR 50.0 % over 2 seeds, target >= 80: NO; '
                        'CSRT 7.5 %, target >= CSRT + 20: yes')
    default['sequences']['table_top_seed1']['auc'] = 0.81
    default['sequences']['people_near_camera_seed1']['success_rate'] = 0.85
    lines = bench.criteria(bench.per_scene({'default': default, 'segmentation off': off}))
    assert lines == ['table_top: default >= segmentation off in SR and AUC on every seed (2): yes',
                     'people_near_camera: mean SR 90.0 % over 2 seeds, target >= 80: yes']


def test_table_has_a_row_per_seed_and_a_mean_per_scene():
    table = bench.per_scene({'default': _summary({'shelf': (1.0, 0.8), 'shelf_seed1': (0.5, 0.6)}),
                             'CSRT': _summary({'shelf': (1.0, 0.9)})})
    rows = bench.format_table(table, ['default', 'CSRT']).splitlines()
    assert rows[2:] == ['| shelf | 0 | 100.0 / 80.0 | 100.0 / 90.0 |',
                        '| shelf | 1 | 50.0 / 60.0 | – |',
                        '| **shelf** | mean | 75.0 / 70.0 | 100.0 / 90.0 |']
