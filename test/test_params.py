# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

from mmdff_ros.params import default_config_path, load_params, ParamError, read_params_file
import pytest


def test_defaults_load_from_the_one_yaml():
    p = load_params()
    assert default_config_path().name == 'tracker.yaml'
    assert p.features.backbone in ('mobilenet_v2', 'vgg16')
    assert p['features.modalities'] == ['rgb', 'depth']
    assert isinstance(p.slop, float)


def test_overrides_are_type_checked_and_names_must_exist():
    p = load_params({'slop': 1, 'features.modalities': ['rgb']})
    assert p.slop == 1.0 and isinstance(p.slop, float)
    assert p.features.modalities == ['rgb']
    with pytest.raises(ParamError, match='unknown parameter'):
        load_params({'ccot.no_such_thing': 1})
    with pytest.raises(ParamError, match='expected'):
        load_params({'queue_size': 'ten'})
    with pytest.raises(ParamError, match='expected'):
        load_params({'debug_image': 1})


def test_ros_style_and_plain_files(tmp_path):
    ros = tmp_path / 'ros.yaml'
    ros.write_text('tracker:\n  ros__parameters:\n    slop: 0.5\n'
                   '    ccot:\n      search_area_scale: 3.0\n')
    assert read_params_file(ros) == {'slop': 0.5, 'ccot.search_area_scale': 3.0}
    plain = tmp_path / 'plain.yaml'
    plain.write_text('features:\n  backbone: vgg16\n')
    assert load_params(read_params_file(plain)).features.backbone == 'vgg16'
    bad = tmp_path / 'bad.yaml'
    bad.write_text('a: [1,\n')
    with pytest.raises(ParamError, match='cannot read'):
        read_params_file(bad)


def test_every_parameter_is_documented_in_the_yaml_and_docs_parameters_md():
    from pathlib import Path
    import sys

    from mmdff_ros.params import default_tuning_path, parameter_descriptions
    root = Path(__file__).resolve().parents[1]
    docs = {**parameter_descriptions(), **parameter_descriptions(default_tuning_path())}
    missing = [n for n in load_params().flat() if not docs.get(n)]
    assert not missing, f'parameters without a comment in tracker.yaml / tuning.yaml: {missing}'
    sys.path.insert(0, str(root / 'scripts'))
    from params_table import PAGE, params_page
    assert PAGE.read_text() == params_page(), \
        'docs/parameters.md is stale: run python scripts/params_table.py'


def test_ros_parameters_are_few_with_one_line_comments_and_tuning_constants_are_documented():
    """Issue 32: at most 60 ROS parameters, comments <= 100 characters; docs/tuning.md."""
    from pathlib import Path
    import re

    from mmdff_ros.params import parameter_descriptions, ros_parameter_names, tuning_names
    ros, tuning = ros_parameter_names(), tuning_names()
    assert len(ros) <= 60 and not set(ros) & set(tuning)
    assert set(ros) | set(tuning) == set(load_params().flat())
    long = {n: len(c) for n, c in parameter_descriptions().items() if len(c) > 100}
    assert not long, f'tracker.yaml comments over 100 characters: {long}'
    page = (Path(__file__).resolve().parents[1] / 'docs' / 'tuning.md').read_text()
    headed = set(re.findall(r'^- `([\w.]+)`', page, re.M))
    assert headed == set(tuning), (sorted(set(tuning) - headed), sorted(headed - set(tuning)))


def test_a_tuning_file_overrides_the_installed_constants(tmp_path):
    tuning = tmp_path / 't.yaml'
    tuning.write_text('ccot:\n  learning_rate: 0.02\n')
    p = load_params({'tuning_file': str(tuning), 'occlusion.peaks': 1})
    assert p.ccot.learning_rate == 0.02 and p.occlusion.peaks == 1
    changed = ('tuning_file', 'ccot.learning_rate', 'occlusion.peaks')
    rest = {k: v for k, v in p.flat().items() if k not in changed}
    assert rest == {k: v for k, v in load_params().flat().items() if k not in changed}
    # evaluate --config: one file with keys of both, tuning_file among them
    config = tmp_path / 'c.yaml'
    config.write_text(f'slop: 0.5\ntuning_file: {tuning}\nccot:\n  cg_iter: 3\n')
    p = load_params(read_params_file(config))
    assert (p.slop, p.ccot.learning_rate, p.ccot.cg_iter) == (0.5, 0.02, 3)
    tuning.write_text('queue_size: 3\n')
    with pytest.raises(ParamError, match='queue_size is a ROS parameter'):
        load_params({'tuning_file': str(tuning)})
    with pytest.raises(ParamError, match='no such file'):
        load_params({'tuning_file': 'no_such_tuning.yaml'})


def test_when_a_change_applies_and_range_checks():
    from fnmatch import fnmatchcase

    from mmdff_ros.params import applies, check_ranges, NEXT_INIT, RESTART, SIGNED
    names = list(load_params().flat())
    for pattern in RESTART + NEXT_INIT + SIGNED:  # no stale name
        assert any(fnmatchcase(n, pattern) for n in names), pattern
    assert applies('features.backbone') == applies('queue_size') == 'restart'
    assert applies('ccot.learning_rate') == 'next init'
    assert applies('occlusion.occluder_threshold') == applies('log_throttle') == 'next frame'
    check_ranges(load_params())  # the defaults pass
    check_ranges(load_params({'ccot.interpolation_bicubic_a': -0.5}))
    for overrides, match in (({'occlusion.depth_max': -1.0}, 'depth_max must be >= 0'),
                             ({'slop': float('nan')}, 'slop must be finite'),
                             ({'ccot.learning_rate': 1.5}, r'must lie in \[0, 1\]'),
                             ({'occlusion.noise_model': [2.3, -1.0, 0.0]}, 'must be >= 0'),
                             ({'redetection.tile_spacing': 0.0}, 'must be > 0'),
                             ({'depth_scale.min_factor': 6.0}, 'must not exceed')):
        with pytest.raises(ParamError, match=match):
            check_ranges(load_params(overrides))
