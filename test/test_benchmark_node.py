# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The pure parts of scripts/benchmark_node.py: pass order, matching, figures (no processes)."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

_SPEC = importlib.util.spec_from_file_location(
    'benchmark_node', Path(__file__).resolve().parents[1] / 'scripts' / 'benchmark_node.py')
bench = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(bench)

MS = 1_000_000  # ns


def test_passes_alternate_without_repeating_a_frame_at_the_turns():
    assert bench.pass_indices(4, 11) == [0, 1, 2, 3, 2, 1, 0, 1, 2, 3, 2]
    assert bench.pass_indices(1, 3) == [0, 0, 0]
    order = bench.pass_indices(150, 3 * 150 - 2)  # three passes, as --loops 3 sends
    assert order[:150] == list(range(150)) and order[149:299] == list(range(149, -1, -1))
    assert all(abs(a - b) == 1 for a, b in zip(order, order[1:]))
    with pytest.raises(ValueError):
        bench.pass_indices(0, 5)


def test_percentiles_against_sorted_values():
    values = list(np.random.default_rng(0).uniform(0, 100, 201))
    ordered = sorted(values)
    got = bench.percentiles(values)
    assert got['p50'] == pytest.approx(ordered[100])  # 201 values: the middle one
    assert got['p95'] == pytest.approx(ordered[190])  # linear rank 0.95 * 200 = 190
    assert got['max'] == ordered[-1]
    assert bench.percentiles([]) == {'p50': None, 'p95': None, 'max': None}


def _stream(n_sent, answered, latency_ms=40, period_ms=33, init_extra_ms=0, states=None):
    """Sent frames every period_ms; the given positions answered latency_ms after capture."""
    sent = [(k % 10, 10**12 + k * period_ms * MS) for k in range(n_sent)]
    bboxes = {}
    for k in answered:
        stamp = sent[k][1]
        extra = init_extra_ms if k == answered[0] else 0
        bboxes[stamp] = (stamp + (latency_ms + extra) * MS, (10.0, 10.0, 20.0, 20.0))
    bboxes[123] = (456, None)  # a stamp that was never sent: ignored
    return sent, bboxes, {sent[k][1]: s for k, s in (states or {}).items()}


def test_match_results_by_stamp():
    sent, bboxes, states = _stream(5, [0, 2, 3], states={2: 'tracking'})
    records = bench.match_results(sent, bboxes, states)
    assert [r['answered'] for r in records] == [True, False, True, True, False]
    assert [r['index'] for r in records] == [0, 1, 2, 3, 4]
    assert records[2]['latency_ms'] == pytest.approx(40.0)
    assert records[2]['state'] == 'tracking' and records[3]['state'] is None
    assert records[1]['box'] is None and records[1]['latency_ms'] is None


def test_stream_figures_counts_from_the_first_result():
    # Initialisation takes 500 ms: frames 1..15 are dropped, then every second frame answered.
    answered = [0] + list(range(16, 60, 2))
    sent, bboxes, states = _stream(60, answered, init_extra_ms=500)
    records = bench.match_results(sent, bboxes, states)
    fig = bench.stream_figures(records, 0, sent[0][1])
    assert fig['first_result_pos'] == 0
    assert fig['first_result_ms'] == pytest.approx(540.0)
    assert fig['answered'] == len(answered)
    assert fig['answered_fraction'] == pytest.approx(len(answered) / 60)
    assert fig['unanswered'] == 60 - len(answered)
    # 23 results over frames 0..58 of capture time, 58 periods of 33 ms
    assert fig['results_per_s'] == pytest.approx((len(answered) - 1) / (58 * 0.033))
    assert fig['latency_ms']['p50'] == pytest.approx(40.0)  # the init frame's 540 ms excluded
    assert fig['latency_ms']['max'] == pytest.approx(40.0)


def test_stream_figures_with_a_box_sent_on_the_topic_later():
    # Idle answers before the box (frame 10); the box applies to frame 11, answered first.
    answered = list(range(0, 11)) + list(range(11, 30, 3))
    states = dict.fromkeys(range(11), 'idle')
    sent, bboxes, st = _stream(30, answered, states=states)
    for k in range(11):
        bboxes[sent[k][1]] = (bboxes[sent[k][1]][0], None)  # idle: empty polygon
    records = bench.match_results(sent, bboxes, st)
    roi_sent = sent[10][1] + 2 * MS
    fig = bench.stream_figures(records, 10, roi_sent)
    assert fig['first_result_pos'] == 11
    # frame 11 is captured 33 ms after frame 10, the box 2 ms after frame 10
    assert fig['first_result_ms'] == pytest.approx(33 - 2 + 40)
    assert fig['sent'] == 20 and fig['answered'] == len(range(11, 30, 3))
    assert fig['answered_fraction_from_init'] == pytest.approx(7 / 20)


def test_stream_figures_without_any_result():
    sent, bboxes, states = _stream(10, [])
    fig = bench.stream_figures(bench.match_results(sent, bboxes, states), 0, sent[0][1])
    assert fig['first_result_pos'] is None and fig['results_per_s'] is None
    assert fig['answered_fraction_from_init'] == 0.0 and fig['unanswered'] == 10


def test_accuracy_holds_the_last_box_for_unanswered_frames():
    gt = [(10.0, 10.0, 20.0, 20.0), (10.0, 10.0, 20.0, 20.0), (60.0, 60.0, 20.0, 20.0),
          (60.0, 60.0, 20.0, 20.0)]
    records = [{'index': i, 'answered': i in (0, 1, 3), 'box': gt[i] if i in (0, 1, 3) else None}
               for i in range(4)]
    acc = bench.accuracy(records, gt, 0)
    # frame 0 (init) excluded; answered 1 and 3 are right; frame 2 holds frame 1's box: wrong
    assert acc['answered_frames'] == 2 and acc['success_answered'] == 1.0
    assert acc['success_all_frames_held'] == pytest.approx(2 / 3)


def test_cpu_percent_and_thread_rows():
    before = {'wall': 10.0, 'cpu': 1.0, 'threads': {1: ('python', 0.5), 2: ('dds', 0.1)}}
    after = {'wall': 12.0, 'cpu': 2.5,
             'threads': {1: ('python', 1.5), 2: ('dds', 0.2), 3: ('new', 0.3)}}
    assert bench.cpu_percent(before, after) == pytest.approx(75.0)
    rows = bench.thread_cpu(before, after)
    assert [(r['tid'], round(r['cpu_pct'])) for r in rows] == [(1, 50), (3, 15), (2, 5)]
    assert bench.cpu_percent(before, before) is None


def test_tracker_command_for_each_way_of_starting_it():
    """Python -m, ros2 run and ros2 launch: the node in NAMESPACE on the camera topics."""
    def args(*argv):
        return bench.build_parser().parse_args(list(argv))

    box = [1, 2, 3, 4]
    module = bench.tracker_command(args('--params-file', 'p.yaml', '--num-threads', '2'), box)
    assert module[1:3] == ['-m', 'mmdff_ros.ros.node'] and module[3] == '--ros-args'
    assert module[4:] == ['-r', f'__ns:={bench.NAMESPACE}', '--params-file', 'p.yaml',
                          '-p', 'initial_bbox:=[1, 2, 3, 4]', '-p', 'num_threads:=2']
    run = bench.tracker_command(args('--start', 'ros2-run'), box)
    assert run[:5] == ['ros2', 'run', 'mmdff_ros', 'tracker', '--ros-args']
    assert run[5:] == module[4:6] + ['-p', 'initial_bbox:=[1, 2, 3, 4]']
    launch = bench.tracker_command(args('--start', 'ros2-launch', '--params-file', 'p.yaml'), box)
    assert launch[:4] == ['ros2', 'launch', 'mmdff_ros', 'tracker.launch.py']
    given = dict(a.split(':=', 1) for a in launch[4:])
    assert given == {'namespace': bench.NAMESPACE, 'camera': bench.NAMESPACE,
                     'color_topic': 'color/image_raw', 'depth_topic': 'depth/image_raw',
                     'camera_info_topic': 'color/camera_info', 'params_file': 'p.yaml',
                     'initial_bbox': '[1, 2, 3, 4]'}
    # the camera publishes bench.INPUTS under NAMESPACE: the remapped names are those
    assert {given[k] for k in ('color_topic', 'depth_topic', 'camera_info_topic')} == \
        set(bench.INPUTS)
    with pytest.raises(bench.BenchmarkError, match='no --num-threads'):
        bench.tracker_command(args('--start', 'ros2-launch', '--num-threads', '1'), box)


def test_node_pid_finds_the_process_under_a_wrapper():
    """As under ros2 run: a Python process that waits for its child."""
    import os
    import signal
    import subprocess
    import sys
    import time
    wrapper = subprocess.Popen([sys.executable, '-c', 'import subprocess, sys; subprocess.run('
                                '[sys.executable, "-c", "import time; time.sleep(30)"])'])
    child = wrapper.pid
    try:
        deadline = time.monotonic() + 10
        while child == wrapper.pid and time.monotonic() < deadline:
            time.sleep(0.05)
            child = bench.node_pid(wrapper.pid)
        assert child != wrapper.pid
        assert 'time.sleep(30)' in Path(f'/proc/{child}/cmdline').read_text()
    finally:
        if child != wrapper.pid:
            os.kill(child, signal.SIGKILL)
        wrapper.kill()
        wrapper.wait()
