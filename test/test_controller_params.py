# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Run-time parameters through the TrackingController (ROS-free), as ``ros2 param set`` gives them.

The controller checks new parameters at once (``check_params``) and hands them to the tracker
between frames (``update_params``); the MMDFF tracker gives each component its own, which keeps
its state. "next frame" parameters must act on the next frame, "next init" ones (``ccot.*``)
only from the next initialisation, restart-only and bad values are refused with a reason.
"""
from fakes import FakeFeatures
from mmdff_ros.controller import TrackingController
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.frame import TRACKING
from mmdff_ros.occlusion import DepthScale, OcclusionStateMachine, ReDetector, TargetDepthModel
from mmdff_ros.params import applies, load_params
from mmdff_ros.segmentation import DepthSegmenter
from mmdff_ros.tracker import MMDFFTracker
import pytest

SECTIONS = ('occlusion.', 'redetection.', 'depth_scale.', 'segmentation.')
BASE = {'segmentation.enabled': True}


@pytest.fixture(scope='module')
def seq():
    return generate_sequence('translation', n_frames=8, size=(160, 120))


def tracking(seq, overrides=BASE, frames=3):
    """Return (tracker, controller) after ``frames`` tracked frames of ``seq``."""
    tracker = MMDFFTracker(load_params(overrides), FakeFeatures())
    controller = TrackingController(tracker)
    controller.request_init(seq.boxes[0], 'test')
    for frame in seq.frames[:frames]:
        assert controller.step(frame).result.state == TRACKING
    return tracker, controller


def changed(value):
    """Return another valid value of a parameter (fractions stay fractions, min <= max)."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, float):
        return value * 0.5
    if isinstance(value, list):
        return [changed(v) for v in value]
    return {'replace': 'combine'}[value]   # depth_scale.mode, the one string of these sections


def settings(component) -> str:
    """Return the component's attributes once reset (its settings and its initial state)."""
    component.reset()
    return repr(sorted(vars(component).items()))   # repr: NaN states compare equal


def test_every_next_frame_parameter_reaches_its_component_at_the_next_frame(seq):
    tracker, controller = tracking(seq)
    old = tracker.params
    new = old.with_overrides({
        name: changed(value) for name, value in old.flat().items()
        if name.startswith(SECTIONS) and applies(name) == 'next frame'
        and name != 'segmentation.enabled'})
    controller.update_params(new)
    occ = tracker.occlusion
    assert occ.machine.update_score_ratio == old.occlusion.update_score_ratio  # not yet
    controller.step(seq.frames[3])
    assert tracker.params is new
    assert (occ.enabled, occ.peaks, occ.peak_score_ratio) == (
        new.occlusion.enabled, new.occlusion.peaks, new.occlusion.peak_score_ratio)
    for live, fresh in ((occ.depth_model, TargetDepthModel(new)),
                        (occ.machine, OcclusionStateMachine(new)),
                        (occ.depth_scale, DepthScale(new)), (occ.redetector, ReDetector(new))):
        assert settings(live) == settings(fresh), type(live).__name__
    assert vars(tracker.segmenter) == vars(DepthSegmenter(new))


def test_new_settings_keep_the_occlusion_state(seq):
    tracker, controller = tracking(seq)
    occ = tracker.occlusion
    scores, velocity = list(occ.machine._scores), occ.redetector.velocity
    reference = occ.depth_scale.reference_depth
    assert scores and velocity != (0.0, 0.0) and reference is not None
    controller.update_params(tracker.params.with_overrides({
        'occlusion.match_std': 2.0, 'redetection.velocity_smoothing': 0.0}))
    controller.step(seq.frames[3])
    assert occ.depth_model.match_std == 2.0 and occ.redetector.velocity_smoothing == 0.0
    assert len(occ.machine._scores) >= len(scores) and occ.depth_scale.reference_depth == reference
    assert occ.redetector.velocity == velocity   # smoothing 0: the velocity stays as it was


def test_predict_every_frame_switched_off_searches_at_the_position_alone(seq):
    tracker, controller = tracking(seq, {})
    searched = []
    detect = tracker.ccot.detect

    def spy(frame, prev, scale_factors, centers, peaks):
        searched.append(centers)
        return detect(frame, prev, scale_factors, centers, peaks)
    tracker.ccot.detect = spy
    controller.step(seq.frames[3])
    assert searched[-1] is not None   # the target moves: the constant-velocity prediction
    controller.update_params(tracker.params.with_overrides(
        {'redetection.predict_every_frame': False}))
    controller.step(seq.frames[4])
    assert searched[-1] is None


def test_segmentation_switched_on_and_off_while_tracking(seq):
    tracker, controller = tracking(seq, {'segmentation.enabled': False})
    assert 'segmentation' not in controller.step(seq.frames[3]).result.timings
    controller.update_params(tracker.params.with_overrides({'segmentation.enabled': True}))
    step = controller.step(seq.frames[4])
    assert 'segmentation' in step.result.timings and step.result.box is not None
    assert 'segmentation' in controller.step(seq.frames[5]).result.timings
    controller.update_params(tracker.params.with_overrides({'segmentation.enabled': False}))
    step = controller.step(seq.frames[6])
    assert tracker.segmenter is None and 'segmentation' not in step.result.timings
    assert step.result.box == pytest.approx(tracker.ccot.box)   # the filter's box again


def test_next_init_parameters_wait_for_the_next_initialisation(seq):
    tracker, controller = tracking(seq)
    old = tracker.params.ccot.search_area_scale
    new = tracker.params.with_overrides({'ccot.search_area_scale': 2 * old,
                                         'redetection.tile_spacing': 0.25})
    controller.update_params(new)
    controller.step(seq.frames[3])
    redetector = tracker.occlusion.redetector
    assert redetector.tile_spacing == 0.25   # next frame
    # C-COT keeps its search area until re-initialised, and the re-detector's tiles with it
    assert tracker.ccot.p.search_area_scale == old and redetector.search_area_scale == old
    controller.request_init(seq.boxes[4], 'test')
    controller.step(seq.frames[4])
    assert tracker.ccot.p.search_area_scale == 2 * old
    assert tracker.occlusion.redetector.search_area_scale == 2 * old


@pytest.mark.parametrize('name, value, reason', [
    ('segmentation.work_pixels', 50, 'need work_pixels >= 100'),
    ('depth_scale.mode', 'sideways', 'depth_scale.mode must be off, replace or combine'),
    ('redetection.tile_spacing', 0.0, 'redetection.tile_spacing must be > 0'),
    ('occlusion.min_valid_fraction', 1.5, 'must lie in [0, 1]'),
    ('features.backbone', 'vgg16', 'features.backbone: read at start-up only')])
def test_bad_values_are_refused_at_once_and_the_old_ones_stay(seq, name, value, reason):
    tracker, controller = tracking(seq)
    old = tracker.params
    before = {'segmenter': vars(tracker.segmenter).copy(),
              'redetector': vars(tracker.occlusion.redetector).copy(),
              'mode': tracker.occlusion.depth_scale.mode}
    with pytest.raises(ValueError) as refused:   # ParamError, InputError: ValueErrors
        controller.update_params(old.with_overrides({name: value}))
    assert reason in str(refused.value)
    controller.step(seq.frames[3])
    assert tracker.params is old
    assert vars(tracker.segmenter) == before['segmenter']
    assert tracker.occlusion.redetector.tile_spacing == before['redetector']['tile_spacing']
    assert tracker.occlusion.depth_scale.mode == before['mode']


def test_a_tracker_without_update_params_keeps_its_parameters(seq):
    class Plain:
        debug = False

        def initialize(self, frame, box):
            raise AssertionError('not asked')

        def reset(self):
            pass

    controller = TrackingController(Plain())
    controller.update_params(load_params({'occlusion.peaks': 1}))
    assert controller.step(seq.frames[0]).result.box is None   # idle, nothing applied, no error
