# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

import json

from mmdff_ros.eval import baselines
from mmdff_ros.eval import evaluate as E
from mmdff_ros.eval import metrics, trackers
from mmdff_ros.eval.datasets import load_sequence
from mmdff_ros.eval.generator import generate_sequence, write_vot_rgbd
from mmdff_ros.frame import InputError, LOST, TRACKING, TrackResult
import numpy as np
import pytest

STAGES = {'flow', 'hha', 'streams', 'fusion', 'ccot_detect', 'ccot_update', 'occlusion',
          'segmentation', 'other', 'total'}
KEYS = {'frames', 'success_rate', 'auc', 'precision_20px', 'f_score', 'fps'}


@pytest.fixture(scope='module')
def seq_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp('seqs')
    for attribute in ('translation', 'full_occlusion'):
        write_vot_rgbd(generate_sequence(attribute, n_frames=12, size=(160, 120)),
                       root / attribute)
    return root


class StandIn:
    """Replays the ground truth shifted by `offset` px, absent when the GT is absent."""

    def __init__(self, gt, offset=0.0, bad_frame=None):
        self.gt, self.offset, self.bad_frame, self.i = gt, offset, bad_frame, 0

    def initialize(self, frame, box):
        self.i = 0
        return TrackResult(box=tuple(box), score=1.0, state=TRACKING, timings={'total': 5.0})

    def track(self, frame):
        self.i += 1
        if self.i == self.bad_frame:
            raise InputError('depth all NaN')
        g = self.gt[self.i]
        timings = dict.fromkeys(STAGES - {'other', 'total'}, 1.0) | {'total': 10.0 + self.i}
        if g is None:
            return TrackResult(box=None, score=0.1, state=LOST, timings=timings)
        return TrackResult(box=(g[0] + self.offset, g[1], g[2], g[3]), score=0.9, state=TRACKING,
                           timings=timings)


def test_summary_format_files_and_metrics(seq_dir, tmp_path):
    seqs = E.resolve_sequences([str(seq_dir)])
    assert [s.name for s in seqs] == ['full_occlusion', 'translation']
    gts = {s.name: s.groundtruth for s in seqs}
    current = {}

    def factory(name, params):
        class Switch:  # a fresh stand-in per sequence, keyed by the init box

            def initialize(self, frame, box):
                name = next(n for n, g in gts.items() if g[0] == tuple(box))
                current['t'] = StandIn(gts[name], offset=3.0)
                return current['t'].initialize(frame, box)

            def track(self, frame):
                return current['t'].track(frame)
        return Switch()

    params = E.build_params(modalities='rgb,depth', device='cpu')
    summary = E.evaluate(seqs, tmp_path / 'out', 'standin', params, tracker_factory=factory,
                         progress=False, quiet=True)
    on_disk = json.loads((tmp_path / 'out' / 'summary.json').read_text())
    assert on_disk == summary
    assert set(summary) == {'tracker', 'config', 'sequences', 'overall'}
    assert summary['config']['features.modalities'] == ['rgb', 'depth']
    assert summary['config']['device'] == 'cpu'
    assert set(summary['sequences']) == {'full_occlusion', 'translation'}
    for m in summary['sequences'].values():
        assert set(m) == KEYS | {'frames_left_out'} and m['frames'] == 12
    assert set(summary['overall']) == KEYS | {'frames_left_out', 'stages_ms', 'stages_mean_ms'}
    assert set(summary['overall']['stages_ms']) == STAGES
    assert summary['overall']['frames'] == 24
    assert summary['overall']['stages_ms']['total'] == pytest.approx(np.median(np.arange(11, 22)))
    # 'other': the total less the eight stages reported (1 ms each); the means add up
    assert summary['overall']['stages_ms']['other'] == pytest.approx(np.median(np.arange(3, 14)))
    means = summary['overall']['stages_mean_ms']
    assert sum(v for k, v in means.items() if k != 'total') == pytest.approx(means['total'])
    # Metrics recomputed from the written files.
    gt = gts['full_occlusion']
    lines = (tmp_path / 'out' / 'full_occlusion' / 'predictions.txt').read_text().split()
    pred = [None if ln.startswith('nan') else tuple(map(float, ln.split(','))) for ln in lines]
    scores_txt = tmp_path / 'out' / 'full_occlusion' / 'scores.txt'
    scores = list(map(float, scores_txt.read_text().split()))
    assert len(pred) == len(scores) == 12 and pred[0] == pytest.approx(gt[0], abs=1e-3)
    m = summary['sequences']['full_occlusion']
    assert m['success_rate'] == pytest.approx(metrics.success_rate(pred, gt))
    assert m['f_score'] == pytest.approx(metrics.f_score(pred, gt, scores)[2], rel=1e-3)
    assert m['success_rate'] == 1.0  # a 3 px shift keeps IoU > 0.5; absent where GT absent
    pooled = metrics.success_rate(pred + [None] * 12, gt + gts['translation'])
    assert summary['overall']['success_rate'] > pooled   # the translation frames are successes
    assert (tmp_path / 'out' / 'success_plot.png').stat().st_size > 1000
    table = E.format_table(summary)
    assert 'OVERALL' in table and 'ccot_detect 1.0' in table


def test_bad_frames_max_frames_and_video(seq_dir, tmp_path):
    seq = load_sequence(seq_dir / 'translation')
    with pytest.warns(UserWarning, match='depth all NaN'):
        r = E.run_sequence(StandIn(seq.groundtruth, bad_frame=2), seq, max_frames=5,
                           video=tmp_path / 'v.mp4', progress=False)
    assert len(r.boxes) == 5 and r.boxes[2] is None and r.bad_frames == 1
    assert len(r.seconds) == 4   # the initialisation is not timed for fps
    video = tmp_path / 'v.mp4'
    assert ((video.is_file() and video.stat().st_size > 0)
            or len(list((tmp_path / 'v').glob('*.jpg'))) == 5)


def test_cli_errors(seq_dir, tmp_path, capsys):
    assert E.main([str(tmp_path / 'missing'), '--output', str(tmp_path / 'o')]) == 2
    assert 'does not exist' in capsys.readouterr().err
    (tmp_path / 'bad.yaml').write_text('ccot:\n  no_such_parameter: 1\n')
    assert E.main([str(tmp_path), '--output', str(tmp_path / 'o'),
                   '--config', str(tmp_path / 'bad.yaml')]) == 2
    assert 'unknown parameter' in capsys.readouterr().err
    assert E.main([str(tmp_path), str(tmp_path), '--output', str(tmp_path / 'o'),
                   '--groundtruth', 'gt.txt']) == 2
    assert 'exactly one sequence' in capsys.readouterr().err
    with pytest.raises(trackers.UnknownTracker, match='unknown tracker'):
        trackers.create_tracker('siamese', E.build_params())
    with pytest.raises(E.EvaluationError, match='unknown tracker'):
        E.evaluate(E.resolve_sequences([str(seq_dir)]), tmp_path / 'o', 'siamese',
                   E.build_params())


def test_one_registry_builds_every_tracker_behind_the_contract():
    """
    Check evaluate's choices, the Tracker contract and the layering.

    evaluate's choices are the registry's names; each available tracker implements the Tracker
    contract; the core imports nothing from the evaluation layer.
    """
    import ast
    from pathlib import Path

    from mmdff_ros.frame import Tracker
    assert set(trackers.TRACKERS) == {'mmdff', *baselines.BASELINES}
    for name in trackers.TRACKERS:
        if trackers.available(name):
            assert isinstance(trackers.create_tracker(name), Tracker), name
    package = Path(E.__file__).resolve().parents[1]
    for path in [*package.glob('*.py'), *(package / 'occlusion').glob('*.py'),
                 *(package / 'ccot').glob('*.py'), *(package / 'features').glob('*.py')]:
        tree = ast.parse(path.read_text())
        imported = [n.module or '' for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
        imported += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        assert not any('eval' in m.split('.') for m in imported), path


def test_baselines_unavailable_or_tracking(seq_dir, tmp_path, capsys):
    if not baselines.available('kcf'):
        with pytest.raises(baselines.BaselineUnavailable, match='peers'):
            trackers.create_tracker('kcf')
        assert E.main([str(seq_dir / 'translation'), '--output', str(tmp_path), '--tracker', 'kcf',
                       '--no-progress']) == 3
        assert 'opencv-contrib' in capsys.readouterr().err
        return
    E.main([str(seq_dir / 'translation'), '--output', str(tmp_path), '--tracker', 'csrt',
            '--no-progress'])
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['sequences']['translation']['success_rate'] > 0.8


def test_real_tracker_on_a_short_generated_sequence(tmp_path):
    seq_path = write_vot_rgbd(generate_sequence('translation', n_frames=10, size=(320, 240)),
                              tmp_path / 'translation')
    params = E.build_params(device='cpu')
    summary = E.evaluate(E.resolve_sequences([str(seq_path)]), tmp_path / 'out', 'mmdff', params,
                         progress=False, quiet=True)
    m = summary['sequences']['translation']
    assert m['frames'] == 10
    assert m['success_rate'] > 0.9 and m['precision_20px'] > 0.9
    stages = summary['overall']['stages_ms']
    assert stages['total'] is not None and stages['streams'] is not None
    # every stage of a frame is timed: what no stage accounts for is a small remainder
    means = summary['overall']['stages_mean_ms']
    assert means['occlusion'] > 0 and means['other'] < 0.03 * means['total']


def test_benchmark_report_writes_markdown_even_when_a_tracker_cannot_run(tmp_path):
    from mmdff_ros.eval import report
    md = tmp_path / 'docs' / 'benchmark.md'
    rc = report.main(['--output', str(md), '--work', str(tmp_path / 'work'), '--frames', '3',
                      '--size', '160x120', '--attributes', 'translation', '--runs', 'kcf',
                      '--peers-python', str(tmp_path / 'no-python'), '--no-real-set'])
    text = md.read_text()
    assert '| sequence | frames |' in text and '**Machine:** cpu ' in text
    if baselines.available('kcf'):
        assert rc == 0 and '| OpenCV KCF (RGB) | 3 |' in text
        assert (tmp_path / 'docs' / 'benchmark_success.png').is_file()
    else:
        assert rc == 1 and 'not run: opencv-contrib not available' in text


def test_benchmark_report_real_only_rewrites_just_its_section(tmp_path, monkeypatch):
    """
    Check --real-only and the exit status: 0 when every run scored, 1 when one was skipped.

    The skipped run is KCF with the registry told it cannot be built (whether or not this
    environment has opencv-contrib), so both statuses are checked here.
    """
    from mmdff_ros.eval import report, report_markdown
    write_vot_rgbd(generate_sequence('translation', n_frames=4, size=(160, 120)),
                   tmp_path / 'real' / 'walker')
    md = tmp_path / 'benchmark.md'
    md.write_text('# Benchmark report\n\n## Results\n\nkept\n\n## Plots\n\nplots\n')
    args = ['--output', str(md), '--work', str(tmp_path / 'work'), '--real-only',
            '--no-real-set', '--real', str(tmp_path / 'real'),
            '--peers-python', str(tmp_path / 'no-python')]
    assert report.main(args + ['--runs', 'mmdff']) == 0   # every run scored
    text = md.read_text()
    assert text.startswith('# Benchmark report\n\n## Results\n\nkept\n')
    assert text.index(report_markdown.REAL_HEADING) < text.index('## Plots\n\nplots')
    (row,) = [line for line in text.splitlines() if line.startswith('| walker |')]
    cells = [c.strip() for c in row.strip('|').split('|')]
    assert cells[:3] == ['walker', '4', '0'] and float(cells[3]) > 50   # MMDFF SR on 4 frames
    assert '| **all** | 4 | 0 |' in text and 'not run' not in text
    monkeypatch.setattr(report, 'available', lambda name: name != 'kcf')
    assert report.main(args + ['--runs', 'mmdff,kcf', '--resume']) == 1   # KCF skipped
    text = md.read_text()
    assert 'OpenCV KCF (RGB): not run' in text
    assert text.count(report_markdown.REAL_HEADING) == 1   # replaced, not added again


def test_cli_on_a_bag_with_named_topics(tmp_path, monkeypatch):
    from rosbags.rosbag2 import StoragePlugin
    from test_datasets import _write_bag
    bag = _write_bag(tmp_path / 'rec', StoragePlugin.MCAP)
    (tmp_path / 'gt.txt').write_text('1,2,10,8\n' * 4)
    seen = {}

    def fake_evaluate(seqs, output, tracker, params, **kw):
        seen['seqs'] = seqs
        return {}
    monkeypatch.setattr(E, 'evaluate', fake_evaluate)
    assert E.main([str(bag), '--groundtruth', str(tmp_path / 'gt.txt'), '--output', str(tmp_path),
                   '--color-topic', '/cam/color/image_raw', '--depth-topic',
                   '/cam/depth/image_raw']) == 0
    (seq,) = seen['seqs']
    assert seq.layout == 'bag' and len(seq) == 4
    assert E.main([str(bag), '--groundtruth', str(tmp_path / 'gt.txt'), '--output', str(tmp_path),
                   '--color-topic', '/nope']) == 2
