# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""ApproximateTimeSync without a ROS graph (mirrors message_filters' test_approxsync.py)."""
import random

from mmdff_ros.sync import ApproximateTimeSync, pair_stamps
import pytest

MS = 1_000_000  # ns


class Recorder:

    def __init__(self):
        self.out = []

    def __call__(self, *msgs):
        self.out.append(msgs)


def make(n=2, queue_size=10, slop=0.02):
    rec = Recorder()
    return ApproximateTimeSync(n, queue_size, slop, rec), rec


def test_exact_stamps_always_match_even_with_zero_slop():
    sync, rec = make(slop=0.0)
    for k in range(5):
        sync.add(0, k * 33 * MS, ('c', k))
        sync.add(1, k * 33 * MS, ('d', k))
    assert rec.out == [(('c', k), ('d', k)) for k in range(5)]
    sync.add(0, 1000 * MS, 'c')
    assert not sync.add(1, 1000 * MS + 1, 'd')  # 1 ns apart: slop 0 is exact only


def test_within_slop_matches_outside_does_not_and_spread_is_strict():
    sync, rec = make(slop=0.02)
    sync.add(0, 100 * MS, 'c1')
    assert not sync.add(1, 121 * MS, 'far')  # 21 ms > slop
    assert not sync.add(1, 120 * MS, 'edge')  # |d| <= slop is a candidate, spread < slop fails
    assert sync.add(1, 110 * MS, 'd1')
    assert rec.out == [('c1', 'd1')]
    assert sync.queued() == [0, 2]  # unmatched depths stay queued (not flushed)


def test_nearest_candidate_wins_and_only_matched_messages_are_removed():
    sync, rec = make(slop=0.05)
    sync.add(1, 90 * MS, 'd90')
    sync.add(1, 104 * MS, 'd104')
    sync.add(1, 130 * MS, 'd130')
    sync.add(0, 100 * MS, 'c100')
    assert rec.out == [('c100', 'd104')]
    sync.add(0, 128 * MS, 'c128')
    assert rec.out[-1] == ('c128', 'd130')
    assert sync.queued() == [0, 1]


def test_reordered_arrivals_still_pair_correctly():
    sync, rec = make(slop=0.01)
    stamps = [k * 33 * MS for k in range(8)]
    events = [(0, s, ('c', s)) for s in stamps] + [(1, s + 2 * MS, ('d', s)) for s in stamps]
    random.Random(3).shuffle(events)
    for idx, stamp, msg in events:
        sync.add(idx, stamp, msg)
    assert sorted(rec.out) == sorted((('c', s), ('d', s)) for s in stamps)


def test_queue_eviction_drops_oldest_and_counts_it():
    sync, rec = make(queue_size=3, slop=0.01)
    for k in range(5):  # depth stream stalled: colours pile up
        sync.add(0, k * 33 * MS, k)
    assert sync.queued() == [3, 0] and sync.dropped == [2, 0]
    assert not sync.add(1, 0, 'd0')  # its colour partner was evicted
    assert sync.add(1, 4 * 33 * MS, 'd4')
    assert rec.out == [(4, 'd4')]
    sync.add(0, 5 * 33 * MS, 5)
    assert not sync.add(0, -1, 'ancient')  # older than a full queue: evicted immediately
    assert sync.dropped[0] == 3


def test_a_second_message_with_a_queued_or_just_matched_stamp_is_ignored():
    """
    The first message of a stamp is the camera's; a later one of the same stamp is ignored.

    A malformed or all-invalid image sent with the good frame's header neither replaces it in
    the queue nor pairs once the good pair has gone (message_filters would let it replace it).
    """
    duplicates = []
    rec = Recorder()
    sync = ApproximateTimeSync(2, 3, 0.02, rec, lambda i, s: duplicates.append((i, s)))
    sync.add(0, 5 * MS, 'good')
    assert not sync.add(0, 5 * MS, 'bad')        # queued stamp: the first stays
    sync.add(1, 5 * MS, 'd')
    assert rec.out == [('good', 'd')]
    assert not sync.add(1, 5 * MS, 'nan depth')  # matched stamp: no pair with a later colour
    assert not sync.add(0, 5 * MS, 'bad colour')
    assert sync.queued() == [0, 0] and rec.out == [('good', 'd')]
    assert duplicates == [(0, 5 * MS), (1, 5 * MS), (0, 5 * MS)] and sync.duplicates == [2, 1]
    for k in range(1, 4):  # the memory holds the last queue_size matches only
        sync.add(0, (5 + 33 * k) * MS, 'c')
        sync.add(1, (5 + 33 * k) * MS, 'd')
    sync.add(0, 5 * MS, 'c again')
    assert sync.add(1, 5 * MS, 'd again') and rec.out[-1] == ('c again', 'd again')


def test_reset_forgets_the_matched_stamps_too():
    sync, rec = make()
    sync.add(0, 5 * MS, 'c')
    sync.add(1, 5 * MS, 'd')
    sync.reset()  # a bag loop: the same stamps come again
    sync.add(0, 5 * MS, 'c2')
    assert sync.add(1, 5 * MS, 'd2') and rec.out == [('c', 'd'), ('c2', 'd2')]


def test_three_inputs_need_all_within_slop():
    sync, rec = make(n=3, slop=0.02)
    sync.add(0, 100 * MS, 'c')
    sync.add(1, 115 * MS, 'd')
    assert not sync.add(2, 85 * MS, 'i_far')  # within slop of c, spread to d is 30 ms
    assert sync.add(2, 105 * MS, 'i')
    assert rec.out == [('c', 'd', 'i')]


def test_reset_forgets_queued_messages():
    sync, rec = make()
    sync.add(0, 0, 'c')
    sync.reset()
    assert not sync.add(1, 0, 'd')
    assert sync.queued() == [0, 1]


def test_random_streams_every_output_is_valid_and_good_pairs_are_found():
    """
    Pair jittered 30 Hz colour/depth with drops.

    Each output within slop, each message used once, and every colour whose depth partner arrived
    (within slop/4, others >= 33 ms away) pairs.
    """
    rng = random.Random(7)
    slop = 0.01
    sync, rec = make(queue_size=5, slop=slop)
    events, expected = [], set()
    for k in range(200):
        t = k * 33 * MS
        has_c, has_d = rng.random() > 0.1, rng.random() > 0.1
        if has_c:
            events.append((t + rng.randint(0, 3 * MS), 0, ('c', k), t))
        if has_d:
            events.append((t + rng.randint(0, 3 * MS), 1, ('d', k), t + rng.randint(0, 2 * MS)))
        if has_c and has_d:
            expected.add(k)
    events.sort(key=lambda e: e[0])  # arrival order, slightly shuffled relative to stamps
    stamps = {}
    for _, idx, msg, stamp in events:
        stamps[msg] = stamp
        sync.add(idx, stamp, msg)
    used = [m for pair in rec.out for m in pair]
    assert len(used) == len(set(used))
    for c, d in rec.out:
        assert abs(stamps[c] - stamps[d]) < slop * 1e9
        assert c[1] == d[1]
    assert {c[1] for c, _ in rec.out} == expected


@pytest.mark.parametrize('kwargs', [{'n_inputs': 0}, {'queue_size': 0}, {'slop': -1.0},
                                    {'slop': float('nan')}])
def test_bad_settings_are_rejected(kwargs):
    args = {'n_inputs': 2, 'queue_size': 10, 'slop': 0.02, 'callback': print}
    args.update(kwargs)
    with pytest.raises(ValueError):
        ApproximateTimeSync(**args)


def test_pair_stamps_gives_positions_within_each_stream_in_firing_order():
    arrivals = [(0, 0), (1, 90 * MS), (0, 100 * MS), (1, 104 * MS), (0, 130 * MS),
                (1, 5 * MS), (1, 128 * MS)]
    # online, like the node: colour 1 (100 ms) takes depth 0 (90 ms), the only one queued when
    # it arrives, although depth 1 (104 ms) comes later and is nearer; colour 0 waits for depth 2
    assert pair_stamps(arrivals, 2, 10, 0.02) == [(1, 0), (0, 2), (2, 3)]
    assert pair_stamps(arrivals, 2, 10, 0.0) == []
