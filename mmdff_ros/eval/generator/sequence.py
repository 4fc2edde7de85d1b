# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Generated sequences (ROS-free).

The attributes, :func:`generate_sequence` and the VOT-RGBD writer (``generate_sequences``).
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import cv2
import numpy as np

from .objects import ObjectScene
from .people import people_scenario
from .render import _room_textures, Renderer
from .scene import Box, FOCAL_640, FPS, GeneratorError, OBJECT_BLUR_EXPOSURE, \
    OBJECT_BLUR_STEPS, SCENE_FPS
from .sensor import sensor_colour, sensor_depth
from .support import support_scenario
from .truth import _surface_centroid, ground_truth, visible_extent
from ..datasets import write_groundtruth
from ...frame import Frame, Intrinsics
from ...params import Params, params_or_default


ATTRIBUTES = ('translation', 'full_occlusion', 'partial_occlusion', 'fast_motion',
              'scale_change', 'illumination', 'camera_motion', 'small_target',
              # harder scenes, modelled on the recordings robots meet: a static camera with people
              # walking between it and the target; a hand-held camera (shake, motion blur, frame
              # drops, RealSense's invalid depth band); a look-alike crossing in front; the
              # camera panning away from the target and back.
              'person_crossing', 'handheld', 'distractor_crossing', 'out_of_view',
              # people as the target (issue 11), seen by a static high-mounted structured-light
              # camera at 15-20 fps: an articulated walker entering at the bottom edge, turning,
              # crossing and touching others, leaving at a corner (``people_scenario``).
              'person_walk_in', 'people_touching', 'person_turning',
              # scenes where colour is weak and depth or motion should carry the target: dim
              # light with high-gain sensor noise; a target in front of a backdrop printed with
              # look-alike texture; a fast target smeared by its own motion blur (static camera).
              'dim_light', 'camouflage', 'motion_blur')
PEOPLE_ATTRIBUTES = ('person_walk_in', 'people_touching', 'person_turning')
# Scenes reproducing what failed on real recordings (issue 20), a group of their own outside the
# report's generated set: a rigid object standing on a table among others, a notebook in front,
# seen by a hand-held camera looking down; an object on a shelf against a wall
# (``support_scenario``); people near a high camera at a low frame rate, entering seen from
# behind among others in similar dark clothes (``people_scenario``).
SUPPORT_ATTRIBUTES = ('table_top', 'shelf')
NEAR_PEOPLE_ATTRIBUTES = ('people_near_camera',)
REAL_FAILURE_ATTRIBUTES = SUPPORT_ATTRIBUTES + NEAR_PEOPLE_ATTRIBUTES
_FIRST_SCENES = ATTRIBUTES
ATTRIBUTES += REAL_FAILURE_ATTRIBUTES
WALKER_ATTRIBUTES = PEOPLE_ATTRIBUTES + NEAR_PEOPLE_ATTRIBUTES
# Scenes outside ``ATTRIBUTES`` (which the demo and the benchmarks offer), for one feature each:
# a full occlusion longer than occlusion.lost_after_frames, after which the target comes out at
# another depth, with a smaller look-alike in view (issue 19: a detector's re-acquisition;
# ``others[i][0]`` is the look-alike's box).
EXTRA_ATTRIBUTES = ('long_occlusion',)


def _stream(attribute: str) -> int:
    """
    Return the index of a scene's random stream (the scene must be known).

    Its place among the first 18 scenes, else 18 + its place in its own group: a group added
    later changes no other scene's frames.
    """
    if attribute in _FIRST_SCENES:
        return _FIRST_SCENES.index(attribute)
    group = REAL_FAILURE_ATTRIBUTES if attribute in REAL_FAILURE_ATTRIBUTES else EXTRA_ATTRIBUTES
    return len(_FIRST_SCENES) + group.index(attribute)


@dataclass
class GeneratedSequence:
    """A rendered sequence; ``boxes[i]``: exact ground truth of ``frames[i]`` (None: absent)."""

    name: str
    frames: list[Frame]
    boxes: list[Optional[Box]]
    attributes: tuple[str, ...]
    visible_fraction: list[float] = field(default_factory=list)  # per frame, of the silhouette
    masks: Optional[list[np.ndarray]] = None  # visible target pixels (H x W bool), on request
    # per frame, the 3-D centroid (x, y, z m, colour optical frame) of the target's visible
    # surface: what a depth camera sees of it (None while ``boxes`` is None)
    points: list[Optional[tuple[float, float, float]]] = field(default_factory=list)
    # per frame, the boxes of the other moving objects (distractors, occluders) in scene order,
    # by the target's definition (None: hidden); empty lists in the people scenes
    others: list[list[Optional[Box]]] = field(default_factory=list)


def default_intrinsics(width: int, height: int) -> Intrinsics:
    """Return the generator's camera: 550 px focal at 640 px width, principal point centred."""
    f = FOCAL_640 * width / 640.0
    return Intrinsics(f, f, (width - 1) / 2.0, (height - 1) / 2.0)


def frame_times(attribute: str, rng: np.random.Generator, n: int) -> np.ndarray:
    """
    Return the sensor frame index of each delivered frame.

    Consecutive, except that the hand-held recording drops 1-2 frames now and then (USB
    bandwidth, a busy robot computer).
    """
    steps = np.ones(n, np.int64)
    if attribute == 'handheld':
        drops = rng.random(n) < 0.07
        steps[drops] += rng.integers(1, 3, n)[drops]
    steps[0] = 0
    return np.cumsum(steps)


def _checked_size(attribute: str, n_frames: int, size: tuple[int, int]) -> tuple[int, int]:
    """Return (width, height) of ``size``; GeneratorError for arguments no scene can take."""
    known = ATTRIBUTES + EXTRA_ATTRIBUTES
    if attribute not in known:
        raise GeneratorError(f'unknown attribute {attribute!r}; '
                             f'choose from {", ".join(known)}')
    if n_frames < 1:
        raise GeneratorError(f'n_frames must be >= 1, got {n_frames}')
    width, height = (int(v) for v in size)
    if width < 64 or height < 48:
        raise GeneratorError(f'image size {width}x{height} is too small (min 64x48)')
    return width, height


def _scene_family(attribute: str, rng: np.random.Generator, n: int, fx: float):
    """Return the attribute's frame index -> Scene (its family's parts drawn from ``rng``)."""
    if attribute in WALKER_ATTRIBUTES:
        return people_scenario(attribute, rng, n)
    if attribute in SUPPORT_ATTRIBUTES:
        return support_scenario(attribute, rng, n)
    return ObjectScene(attribute, rng, n, fx)


def _frame_truth(attribute: str, scene, ids: np.ndarray, silhouettes, width: int, height: int):
    """
    Return one frame's target pixels, ground-truth box, visible fraction and the others' boxes.

    The people scenes' box is the target's visible extent (no other boxes), the others' the
    box of the full silhouette (``truth``).
    """
    target = (ids >= 0) & (ids < scene.target_parts)
    if attribute in WALKER_ATTRIBUTES:
        box, fraction = visible_extent(target, silhouettes[:scene.target_parts], width, height)
        return target, box, fraction, []
    box, fraction = ground_truth(silhouettes[0], int(np.count_nonzero(target)), width, height)
    others = [ground_truth(sil, int(np.count_nonzero(ids == k)), width, height)[0]
              for k, sil in enumerate(silhouettes[1:], start=1)]
    return target, box, fraction, others


def generate_sequence(attribute: str, n_frames: int = 100, seed: int = 0,
                      size: tuple[int, int] = (640, 480), return_masks: bool = False,
                      params: Optional[Params] = None) -> GeneratedSequence:
    """
    Render one scenario; deterministic for (attribute, n_frames, seed, size, params).

    ``params`` (default: config/tracker.yaml) give the depth noise model.

    Motion is defined in seconds (30 Hz stamps; ``handheld`` skips some; the people scenes at
    SCENE_FPS); scheduled events (occluder passes, dimming, the depth sweep, the people's paths)
    in fractions of the sequence, so short sequences still contain them.
    """
    width, height = _checked_size(attribute, n_frames, size)
    noise_model = tuple(float(v) for v in params_or_default(params).occlusion.noise_model)
    rng = np.random.default_rng([seed, _stream(attribute)])
    K = default_intrinsics(width, height)
    renderer = Renderer(width, height, K, _room_textures(rng))
    times = frame_times(attribute, rng, n_frames)
    scene_at = _scene_family(attribute, rng, int(times[-1]) + 1, K.fx)
    fps = SCENE_FPS.get(attribute, FPS)
    frames, boxes, fractions, masks, points, others = [], [], [], [], [], []
    for i in times:
        noise = np.random.default_rng([seed, _stream(attribute), int(i)])
        scene = scene_at(int(i))
        colour, depth, ids, silhouettes = renderer.render(scene)
        if attribute == 'motion_blur':   # object motion blur: average over the exposure
            colour = np.mean([colour] + [renderer.render(scene_at(i - k / OBJECT_BLUR_STEPS
                                                                  * OBJECT_BLUR_EXPOSURE))[0]
                                         for k in range(1, OBJECT_BLUR_STEPS)], axis=0)
        target, box, fraction, other_boxes = _frame_truth(attribute, scene, ids, silhouettes,
                                                          width, height)
        others.append(other_boxes)
        measured = sensor_depth(depth, noise, noise_model, scene.depth_range)
        measured[:, :scene.invalid_band] = np.nan
        frames.append(Frame(sensor_colour(colour, noise, scene.blur, scene.noise), measured, K,
                            i / fps))
        boxes.append(box)
        fractions.append(fraction)
        points.append(None if box is None else _surface_centroid(depth, target, K))
        if return_masks:
            masks.append(target)
    name = attribute if seed == 0 else f'{attribute}_seed{seed}'
    return GeneratedSequence(name, frames, boxes, (attribute,), fractions,
                             masks if return_masks else None, points, others)


def write_vot_rgbd(seq: GeneratedSequence, folder: str | Path) -> Path:
    """
    Write ``seq`` in the VOT-RGBD layout; returns the folder.

    Lossless PNG colour, uint16 mm depth with 0 invalid, groundtruth.txt with nan rows,
    intrinsics.txt 'fx fy cx cy', timestamps.txt: one stamp (s) per frame, which VOT lacks and
    ``load_vot`` reads.
    """
    folder = Path(folder)
    (folder / 'color').mkdir(parents=True, exist_ok=True)
    (folder / 'depth').mkdir(parents=True, exist_ok=True)
    for i, frame in enumerate(seq.frames, start=1):
        cv2.imwrite(str(folder / 'color' / f'{i:08d}.png'),
                    cv2.cvtColor(frame.color, cv2.COLOR_RGB2BGR))
        mm = np.nan_to_num(np.round(frame.depth * 1000.0), nan=0.0)
        cv2.imwrite(str(folder / 'depth' / f'{i:08d}.png'),
                    np.clip(mm, 0, 65535).astype(np.uint16))
    write_groundtruth(folder / 'groundtruth.txt', seq.boxes)
    K = seq.frames[0].intrinsics
    (folder / 'intrinsics.txt').write_text(f'{K.fx} {K.fy} {K.cx} {K.cy}\n')
    (folder / 'timestamps.txt').write_text(''.join(f'{float(f.stamp)!r}\n' for f in seq.frames))
    for attribute in seq.attributes:  # VOT-style per-frame tag: 1 where the attribute applies
        (folder / f'{attribute}.tag').write_text('1\n' * len(seq.frames))
    return folder


def main(argv: Optional[Sequence[str]] = None) -> None:
    """``generate_sequences``: write the generated set in the VOT-RGBD layout."""
    ap = argparse.ArgumentParser(description='Render RGB-D sequences with exact ground truth '
                                             '(VOT-RGBD layout, one folder per attribute).')
    ap.add_argument('--output', '-o', required=True, help='folder to write the sequences into')
    ap.add_argument('--attributes', default=','.join(ATTRIBUTES),
                    help='comma-separated subset of: ' + ', '.join(ATTRIBUTES))
    ap.add_argument('--frames', type=int, default=100, help='frames per sequence')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--size', default='640x480', help='WIDTHxHEIGHT')
    args = ap.parse_args(argv)
    try:
        width, height = (int(v) for v in args.size.lower().split('x'))
    except ValueError:
        ap.error(f'--size must look like 640x480, got {args.size!r}')
    for attribute in [a.strip() for a in args.attributes.split(',') if a.strip()]:
        try:
            seq = generate_sequence(attribute, args.frames, args.seed, (width, height))
        except GeneratorError as exc:
            ap.error(str(exc))
        path = write_vot_rgbd(seq, Path(args.output) / seq.name)
        absent = sum(b is None for b in seq.boxes)
        print(f'{path}: {len(seq.frames)} frames, {absent} with the target absent')
