# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Re-acquisition after a long full occlusion, with and without detector.mode assist.

The generated long_occlusion scene (hidden longer than occlusion.lost_after_frames, out at
another depth) with the detector stand-in (mmdff_ros.eval.detector_standin: noisy boxes of the
target while >= 70 % visible and of a smaller look-alike, 20 % of the sets late and 20 % missing:
the node drops late sets, so both are absent here), through the TrackingController the node
drives. Per seed and mode: the first frame the target is back in the ground truth, the first
with IoU >= 0.5 after it, the success rate (IoU >= 0.5) over the frames from its return, and
the fraction of the hidden frames the tracker reported the target absent (OCCLUDED / LOST: only
then does assist look at the detections).
"""
import argparse
import time

from mmdff_ros.controller import TrackingController
from mmdff_ros.detector import FrameDetections
from mmdff_ros.eval.detector_standin import DetectorStandIn
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.eval.metrics import iou
from mmdff_ros.frame import LOST, OCCLUDED
from mmdff_ros.params import load_params
from mmdff_ros.tracker import MMDFFTracker


def run(seq, mode: str, seed: int) -> tuple[list, list]:
    params = load_params({'detector.mode': mode})
    controller = TrackingController(MMDFFTracker(params))
    stand_in = DetectorStandIn(seq, seed)
    controller.request_init(seq.boxes[0], 'benchmark')
    boxes, states = [], []
    for i, frame in enumerate(seq.frames):
        found = stand_in.detections(i)
        on_time = stand_in.when() == 'on time'
        dets = FrameDetections(found, params.detector, 'stand-in', lambda *a: None) \
            if on_time and mode != 'off' else None
        step = controller.step(frame, detections=dets)
        boxes.append(None if step is None else step.result.box)
        states.append(None if step is None else step.result.state)
    return boxes, states


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--seeds', default='0,1,2,3,4')
    ap.add_argument('--frames', type=int, default=150)
    ap.add_argument('--size', default='320x240')
    args = ap.parse_args()
    size = tuple(int(v) for v in args.size.split('x'))
    for seed in (int(s) for s in args.seeds.split(',')):
        seq = generate_sequence('long_occlusion', args.frames, seed, size)
        hidden = [i for i, b in enumerate(seq.boxes) if b is None]
        back = hidden[-1] + 1
        for mode in ('off', 'assist'):
            t0 = time.perf_counter()
            boxes, states = run(seq, mode, seed)
            absent = sum(states[i] in (OCCLUDED, LOST) for i in hidden) / len(hidden)
            hits = [i for i in range(back, len(seq.frames)) if iou(boxes[i], seq.boxes[i]) >= 0.5]
            rate = len(hits) / (len(seq.frames) - back)
            print(f'seed {seed} {mode:6s}: hidden frames {hidden[0]}-{hidden[-1]} '
                  f'({len(hidden)}), back at {back}; first IoU >= 0.5 at '
                  f'{hits[0] if hits else "never"}; success after the occlusion {rate:.2f}; '
                  f'hidden frames reported absent {absent:.2f} '
                  f'({time.perf_counter() - t0:.0f} s)', flush=True)


if __name__ == '__main__':
    main()
