"""RGB-D occlusion handling and depth-aided scale (DS-KCF style, beyond the MMDFF paper).

Three pieces, each usable alone, and :class:`OcclusionHandler`, which wires them for the tracker:

- :class:`TargetDepthModel`: the target's depth distribution (Camplani et al., BMVC 2015;
  mcamplan/DSKCF_BMVC2015 ``initDistributionFast.m``, ``checkOcclusionsDSKCF_noiseModel.m``):
  a depth histogram of the box, peaks, 1-D k-means seeded by the peaks; the target is the
  nearest significant cluster (on the first frame: of those present in the box centre);
  ``p`` is the fraction of the box nearer than the target.
- :class:`OcclusionStateMachine`: TRACKING -> OCCLUDED -> LOST -> TRACKING on the C-COT score
  (relative to the median of recent confident scores, since absolute C-COT levels depend on the
  features) and the depth assessment.
- :func:`depth_scale_factor`: scale proportional to 1/z relative to a reference frame, smoothed
  in the log domain (a continuous variant of DS-KCF ``getScaleFactorStruct.m``).

Wiring in the tracker (per frame, after ``handler.initialize(frame.depth, box, ccot.scale)``)::

    det = ccot.detect(frame, prev, scale_factors=handler.scale_factors(ccot.scale),
                      centers=<spread over last.search_factor x the search area> if last.redetect,
                      peaks=occlusion.peaks)
    # DS-KCF multi-peak check: a lower peak that shows the target's depth beats a look-alike
    for cand in det.candidates (scoring >= occlusion.peak_score_ratio x the best):
        agrees, a = handler.depth_agrees(frame.depth, cand_box); if agrees: det = cand; break
    d = handler.step(frame.depth, det_box, det.score, det.scale, a)
    if d.commit: ccot.commit(det)
    if d.update_model: ccot.update(frame, prev, det)
    TrackResult(box=ccot.box if d.report_box else None, score=det.score, state=d.state,
                target_depth=d.target_depth)     # ccot.box: held position when not committed

Frame counts (lost_after_frames, ...) are processed frames, not camera frames.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Optional

import numpy as np

from mmdff_ros.frame import LOST, OCCLUDED, TRACKING, InputError

_KMEANS_MAX_ITER = 50
_KMEANS_TOL_M = 1e-4        # k-means stops when no centre moves more than 0.1 mm
_MIN_VALID_PIXELS = 10      # fewer valid depth samples than this is no evidence at all
_MIN_BIN_M = 0.001          # histogram bins never narrower than 1 mm (depth is mm-quantised)


def _params_or_default(params):
    if params is None:
        from mmdff_ros.params import load_params
        params = load_params()
    return params


def depth_noise_std(z_m, coefficients) -> np.ndarray:
    """Kinect axial noise (m) at depth z (m)."""
    a, b, c = coefficients
    z_mm = np.asarray(z_m, dtype=np.float64) * 1000.0
    # DS-KCF noise model (Camplani et al. 2013): sigma(z) = a + b z + c z^2, z and sigma in mm
    return (a + b * z_mm + c * z_mm ** 2) / 1000.0


def _find_peaks(hist: np.ndarray, min_height: float, min_distance: int) -> np.ndarray:
    """Indices of local maxima >= min_height, at least min_distance bins apart (highest first)."""
    padded = np.concatenate(([0.0], hist, [0.0]))
    is_max = (padded[1:-1] >= padded[:-2]) & (padded[1:-1] > padded[2:]) & (hist >= min_height)
    candidates = np.flatnonzero(is_max)
    kept: list[int] = []
    for i in candidates[np.argsort(-hist[candidates], kind='stable')]:
        if all(abs(i - j) >= min_distance for j in kept):
            kept.append(int(i))
    if not kept:  # flat histogram: one cluster at the highest bin
        kept.append(int(np.argmax(hist)))
    return np.sort(np.array(kept))


@dataclass(frozen=True)
class DepthClusters:
    """1-D segmentation of the valid depth samples of a box."""
    labels: np.ndarray    # per valid sample, cluster index
    centres: np.ndarray   # (k,) median depth of each cluster (m)
    stds: np.ndarray      # (k,) robust depth standard deviation (1.4826 MAD) of each cluster (m)
    masses: np.ndarray    # (k,) number of samples in each cluster


def segment_depth(z: np.ndarray, bin_width: float, min_peak_height: float,
                  min_peak_distance: int) -> DepthClusters:
    """Histogram + peaks + 1-D k-means seeded by the peaks (DS-KCF fast depth segmentation).

    z: 1-D array of valid depths (m), not empty. bin_width: histogram bin (m).
    min_peak_height: fraction of the highest bin; min_peak_distance: bins.
    """
    lo = float(z.min())
    n_bins = int((float(z.max()) - lo) // bin_width) + 1
    bin_of = np.minimum(((z - lo) / bin_width).astype(np.int64), n_bins - 1)
    hist = np.bincount(bin_of, minlength=n_bins).astype(np.float64)
    bin_centres = lo + (np.arange(n_bins) + 0.5) * bin_width
    centres = bin_centres[_find_peaks(hist, min_peak_height * hist.max(), min_peak_distance)]
    k = len(centres)
    for _ in range(_KMEANS_MAX_ITER):  # k-means on the histogram: bins weighted by their counts
        assign = np.argmin(np.abs(bin_centres[:, None] - centres[None, :]), axis=1)
        mass = np.bincount(assign, weights=hist, minlength=k)
        total = np.bincount(assign, weights=hist * bin_centres, minlength=k)
        new = np.where(mass > 0, total / np.maximum(mass, 1e-12), centres)
        moved = float(np.max(np.abs(new - centres)))
        centres = new
        if moved < _KMEANS_TOL_M:
            break
    assign = np.argmin(np.abs(bin_centres[:, None] - centres[None, :]), axis=1)
    labels = assign[bin_of]
    masses = np.bincount(labels, minlength=k).astype(np.float64)
    # Median and MAD instead of DS-KCF's mean and std: a few flying pixels or far-wall samples
    # below the peak threshold join the cluster and would otherwise inflate its std, hence the
    # next frame's bin width, until target and occluder merge into one cluster.
    stds = np.zeros(k)
    for j in np.flatnonzero(masses):
        zj = z[labels == j]
        centres[j] = np.median(zj)
        stds[j] = 1.4826 * np.median(np.abs(zj - centres[j]))   # MAD -> std (Gaussian)
    return DepthClusters(labels, centres, stds, masses)


@dataclass(frozen=True)
class DepthAssessment:
    """What the depth inside a candidate box says about the target.

    evidence: enough valid depth in the box to judge (valid_fraction >= occlusion.min_valid_fraction).
    target_depth / target_std (m): the target cluster found in this box; the stored model values
      when the target cluster is not found; NaN when there is no model and no evidence.
    target_found: a significant cluster lies at the stored target depth (within tolerance).
    consistent: the NEAREST significant cluster is the target (DS-KCF's condition to update the
      model; True for a model without depth yet, so the first valid frame seeds it).
    target_fraction: samples of the target cluster / box samples (0 if not found).
    occluder_fraction: DS-KCF p, samples nearer than target_depth - occluder_std * target_std
      outside the target cluster / box samples (all samples of the enlarged box, valid or not).
    valid_fraction: valid depth samples / box samples.
    hole_fraction: drop of valid_fraction below the model's reference (depth that vanished,
      e.g. an occluder nearer than the sensor's minimum range).
    inside_fraction: part of the candidate box inside the image.
    nearest_depth: centre of the nearest significant cluster (m), NaN without evidence.
    """
    evidence: bool
    target_depth: float
    target_std: float
    target_found: bool
    consistent: bool
    target_fraction: float
    occluder_fraction: float
    valid_fraction: float
    hole_fraction: float
    inside_fraction: float
    nearest_depth: float
    nearest_std: float


def _check_depth(depth_m) -> np.ndarray:
    if not isinstance(depth_m, np.ndarray) or depth_m.ndim != 2 or depth_m.size == 0:
        raise InputError(f'depth must be a non-empty H x W array in metres, got '
                         f'{getattr(depth_m, "shape", type(depth_m))}')
    if not np.issubdtype(depth_m.dtype, np.floating):
        raise InputError(f'depth must be floating point metres (NaN invalid), got {depth_m.dtype}')
    return depth_m


def _check_box(box) -> tuple[float, float, float, float]:
    try:
        x, y, w, h = (float(v) for v in box)
    except (TypeError, ValueError):
        raise InputError(f'box must be 4 numbers [x, y, w, h], got {box!r}') from None
    if not all(math.isfinite(v) for v in (x, y, w, h)) or w <= 0 or h <= 0:
        raise InputError(f'box {box!r} must be finite with positive width and height')
    return x, y, w, h


class TargetDepthModel:
    """DS-KCF target depth distribution: stored depth/std of the target cluster.

    ``initialize`` takes the nearest significant cluster of the box; ``assess`` is read-only;
    ``update(assessment)`` adopts the assessed cluster only when it is ``consistent``.
    """

    def __init__(self, params=None):
        p = _params_or_default(params).occlusion
        self.box_enlarge = float(p.box_enlarge)
        self.depth_min = float(p.depth_min)
        self.depth_max = float(p.depth_max)
        self.max_samples = int(p.max_samples)
        self.init_bin_width = float(p.init_bin_width)
        self.noise_model = tuple(float(v) for v in p.noise_model)
        self.noise_bin_factor = float(p.noise_bin_factor)
        self.min_peak_height = float(p.min_peak_height)
        self.min_peak_distance = int(p.min_peak_distance)
        self.min_region_fraction = float(p.min_region_fraction)
        self.min_valid_fraction = float(p.min_valid_fraction)
        self.update_std = float(p.update_std)
        self.match_std = float(p.match_std)
        self.occluder_std = float(p.occluder_std)
        self.min_tolerance = float(p.min_tolerance)
        self.init_centre_fraction = float(p.init_centre_fraction)
        self.reset()

    def reset(self) -> None:
        self.depth: Optional[float] = None   # m; None until a frame with valid depth
        self.std: Optional[float] = None     # m
        self.velocity = 0.0                  # m per update, running average of depth changes
        self.reference_valid_fraction = 0.0
        self.slack = 0.0  # m added to every depth tolerance (the target may have moved while hidden)

    @property
    def has_depth(self) -> bool:
        return self.depth is not None

    def _samples(self, depth_m, box):
        """Valid depth samples of the enlarged box clipped to the image (strided to max_samples),
        the number of samples (valid or not), the part of the box inside the image, and which
        valid samples lie in the central init_centre_fraction of the box."""
        depth_m = _check_depth(depth_m)
        x, y, w, h = _check_box(box)
        ex, ey = 0.5 * self.box_enlarge * w, 0.5 * self.box_enlarge * h
        H, W = depth_m.shape
        x0, y0 = max(0, int(math.floor(x - ex))), max(0, int(math.floor(y - ey)))
        x1, y1 = min(W, int(math.ceil(x + w + ex))), min(H, int(math.ceil(y + h + ey)))
        ix0, iy0 = max(0.0, x), max(0.0, y)
        inside = max(0.0, min(W, x + w) - ix0) * max(0.0, min(H, y + h) - iy0) / (w * h)
        if x1 <= x0 or y1 <= y0:
            return np.empty(0, np.float64), 0, inside, np.empty(0, bool)
        area = (x1 - x0) * (y1 - y0)
        stride = max(1, int(math.ceil(math.sqrt(area / self.max_samples))))
        roi = np.asarray(depth_m[y0:y1:stride, x0:x1:stride], dtype=np.float64)
        with np.errstate(invalid='ignore'):
            valid = np.isfinite(roi) & (roi >= self.depth_min) & (roi <= self.depth_max)
        cols = np.arange(x0, x1, stride) + 0.5 - (x + 0.5 * w)
        rows = np.arange(y0, y1, stride) + 0.5 - (y + 0.5 * h)
        half = 0.5 * self.init_centre_fraction
        central = (np.abs(rows)[:, None] <= half * h) & (np.abs(cols)[None, :] <= half * w)
        return roi[valid], roi.size, inside, central[valid]

    def _significant(self, clusters: DepthClusters, n_samples: int) -> np.ndarray:
        """Indices of clusters of at least min_region_fraction of the box (all if none is)."""
        big = np.flatnonzero(clusters.masses >= self.min_region_fraction * n_samples)
        return big if len(big) else np.flatnonzero(clusters.masses > 0)

    def _cluster_std(self, clusters: DepthClusters, i: int) -> float:
        # DS-KCF: std floored at 2.5 sigma(z) so a flat target does not get a vanishing tolerance
        noise = float(depth_noise_std(clusters.centres[i], self.noise_model))
        return max(self.noise_bin_factor * noise, float(clusters.stds[i]))

    def _tolerance(self, k: float) -> float:
        return max(k * self.std, self.min_tolerance) + self.slack

    def _distance(self, centres):
        """Distance to the stored depth or to its constant-velocity prediction, whichever is
        nearer: fast approach/retreat (hand-held camera, dropped frames) stays consistent."""
        centres = np.asarray(centres)
        return np.minimum(np.abs(centres - self.depth),
                          np.abs(centres - (self.depth + self.velocity)))

    def assess(self, depth_m, box) -> DepthAssessment:
        """Read-only: where is the target's depth in this box, how much of the box occludes it."""
        z, n_samples, inside, central = self._samples(depth_m, box)
        valid_fraction = len(z) / n_samples if n_samples else 0.0
        hole = max(0.0, self.reference_valid_fraction - valid_fraction) if self.has_depth else 0.0
        nan = float('nan')
        if len(z) < _MIN_VALID_PIXELS or valid_fraction < self.min_valid_fraction:
            d = self.depth if self.has_depth else nan
            s = self.std if self.has_depth else nan
            return DepthAssessment(False, d, s, False, False, 0.0, 0.0, valid_fraction, hole,
                                   inside, nan, nan)
        if self.has_depth:  # DS-KCF: bin = max(2.5 sigma(z_prev), std_prev)
            bin_width = max(self.noise_bin_factor
                            * float(depth_noise_std(self.depth, self.noise_model)), self.std)
        else:
            bin_width = self.init_bin_width
        clusters = segment_depth(z, max(bin_width, _MIN_BIN_M), self.min_peak_height,
                                 self.min_peak_distance)
        sig = self._significant(clusters, n_samples)
        if not self.has_depth and central.any():
            # first frame: only clusters present in the box centre (a table or floor strip
            # nearer than the object at the box edge is not the target)
            in_centre = np.bincount(clusters.labels[central], minlength=len(clusters.masses))
            at_centre = sig[in_centre[sig] >= self.min_region_fraction * central.sum()]
            sig = at_centre if len(at_centre) else sig
        nearest = int(sig[np.argmin(clusters.centres[sig])])
        nearest_depth = float(clusters.centres[nearest])
        nearest_std = self._cluster_std(clusters, nearest)
        target: Optional[int]
        if not self.has_depth:
            target, consistent = nearest, True
        else:
            consistent = float(self._distance(nearest_depth)) < self._tolerance(self.update_std)
            if consistent:
                target = nearest
            else:  # occluder in front, or the target moved: the cluster closest to the old depth
                closest = int(sig[np.argmin(self._distance(clusters.centres[sig]))])
                near_old = float(self._distance(clusters.centres[closest])) < self._tolerance(self.match_std)
                target = closest if near_old else None
        if target is None:
            t_depth, t_std, t_frac = self.depth, self.std, 0.0
            outside_target = np.ones(len(z), bool)
        else:
            t_depth, t_std = float(clusters.centres[target]), self._cluster_std(clusters, target)
            t_frac = float(clusters.masses[target]) / n_samples
            outside_target = clusters.labels != target
        # DS-KCF occluder fraction p: nearer than the target by 1.5 std, not the target cluster
        p = float(np.count_nonzero(outside_target & (z < t_depth - self.occluder_std * t_std)))
        return DepthAssessment(True, t_depth, t_std, target is not None, consistent, t_frac,
                               p / n_samples, valid_fraction, hole, inside, nearest_depth,
                               nearest_std)

    def initialize(self, depth_m, box) -> DepthAssessment:
        """Forget the model and take the nearest significant cluster of ``box``."""
        self.reset()
        assessment = self.assess(depth_m, box)
        self.update(assessment)
        return assessment

    def update(self, assessment: DepthAssessment) -> bool:
        """Adopt the assessed target depth if the nearest cluster is the target; True if adopted."""
        if not (assessment.evidence and assessment.consistent):
            return False
        if self.has_depth:
            change = assessment.nearest_depth - self.depth
            self.velocity = 0.5 * (self.velocity + change)
        self.depth, self.std = assessment.nearest_depth, assessment.nearest_std
        self.reference_valid_fraction = assessment.valid_fraction
        return True

    def adopt(self, assessment: DepthAssessment) -> None:
        """Re-detected after a gap: the target cluster found (within the slack) is the target's
        depth now; the old depth velocity means nothing across the gap."""
        if assessment.evidence and assessment.target_found:
            self.depth, self.std = assessment.target_depth, assessment.target_std
            self.velocity = 0.0


@dataclass(frozen=True)
class Decision:
    """What the tracker does with this frame's C-COT detection.

    state: TRACKING / OCCLUDED / LOST (mmdff_ros.frame).
    report_box: output the box (False: report the target absent, box None); the box to report
      is the tracker's box after the optional commit (ccot.box).
    commit: move the tracker to the detection (ccot.commit); False with report_box True means
      hold the previous position (weak peak at a depth that is not the target's).
    update_model: train C-COT on this frame (ccot.update).
    redetect: search an enlarged area next frame; search_factor: its size relative to the
      normal search area (1.0 when not re-detecting).
    reseed_depth: the depth model was re-initialised on the box this frame (set by the handler).
    depth_scale: depth-predicted target scale (same units as ccot.scale), None when unknown or
      depth_scale.mode is off.
    reference_score: the running score statistic the thresholds are relative to.
    reason: short human-readable cause of the state (diagnostics).
    assessment: the depth assessment of the candidate box (None if occlusion is disabled and
      depth scale off).
    """
    state: str
    report_box: bool
    commit: bool
    update_model: bool
    redetect: bool
    search_factor: float
    reference_score: float
    reason: str
    reseed_depth: bool = False
    depth_scale: Optional[float] = None
    assessment: Optional[DepthAssessment] = None

    @property
    def target_depth(self) -> Optional[float]:
        a = self.assessment
        if a is None or not a.target_found or not math.isfinite(a.target_depth):
            return None
        return a.target_depth


class OcclusionStateMachine:
    """TRACKING -> OCCLUDED -> LOST -> TRACKING from the C-COT score and a depth assessment.

    Thresholds on the score are ratios of ``reference_score``: the median of the last
    ``score_window`` scores of frames on which C-COT was trained (confident tracking).
    """

    def __init__(self, params=None):
        p = _params_or_default(params).occlusion
        self.occluder_threshold = float(p.occluder_threshold)
        self.holes_as_occluder = bool(p.holes_as_occluder)
        self.occlusion_score_ratio = float(p.occlusion_score_ratio)
        self.visible_score_ratio = float(p.visible_score_ratio)
        self.resume_score_ratio = float(p.resume_score_ratio)
        self.resume_score_ratio_no_depth = float(p.resume_score_ratio_no_depth)
        self.update_score_ratio = float(p.update_score_ratio)
        self.lost_score_ratio = float(p.lost_score_ratio)
        self.lost_low_score_frames = int(p.lost_low_score_frames)
        self.lost_after_frames = int(p.lost_after_frames)
        self.min_inside_fraction = float(p.min_inside_fraction)
        self.depth_reseed_frames = int(p.depth_reseed_frames)
        self.reacquire_frames = int(p.reacquire_frames)
        self.occluded_search_factor = float(p.occluded_search_factor)
        self.lost_search_factor = float(p.lost_search_factor)
        self.min_tolerance = float(p.min_tolerance)
        self.match_std = float(p.match_std)
        self._scores: deque = deque(maxlen=int(p.score_window))
        self.reset()

    def reset(self) -> None:
        """Start of a sequence: TRACKING, empty score history."""
        self.state = TRACKING
        self._scores.clear()
        self._prev_occluded = False
        self.occluded_frames = 0
        self._low_frames = 0
        self._conflict_frames = 0
        self._reacquire = 0
        self._reacquire_depth = float('nan')

    def reference_score(self, score: float) -> float:
        """Median of recent confident scores; the current score while the history is empty."""
        ref = float(np.median(self._scores)) if self._scores else score
        return max(ref, 1e-6)

    def occluder_evidence(self, a: Optional[DepthAssessment]) -> float:
        if a is None:
            return 0.0
        p = a.occluder_fraction if a.evidence else 0.0
        # depth that vanished counts as a near occluder (below the sensor's minimum range)
        return p + (a.hole_fraction if self.holes_as_occluder else 0.0)

    def step(self, score: float, assessment: Optional[DepthAssessment]) -> Decision:
        """One frame: ``score`` of the candidate, ``assessment`` of its box (None: no depth)."""
        score = float(score) if math.isfinite(float(score)) else 0.0
        ref = self.reference_score(score)
        rel = score / ref
        a = assessment
        occluder = self.occluder_evidence(a)
        heavy = occluder > self.occluder_threshold
        has_model = a is not None and math.isfinite(a.target_depth)
        depth_known = a is not None and a.evidence and has_model
        prev_occluded = self._prev_occluded
        reseed = False
        if self.state == TRACKING:
            # at the border with a weak score and no target depth in the box: it left the view
            left_view = (a is not None and a.inside_fraction < self.min_inside_fraction
                         and not (a.evidence and a.target_found))
            if heavy and rel < self.occlusion_score_ratio:
                self.state, self.occluded_frames = OCCLUDED, 1
                visible = self._visible(rel, a)
                d = self._decision(visible, visible, False, ref, 'occluder in front of the target')
            elif left_view and rel < self.occlusion_score_ratio:
                self.state = LOST
                d = self._decision(False, False, False, ref, 'target left the image')
            else:
                self._low_frames = self._low_frames + 1 if rel < self.lost_score_ratio else 0
                conflict = depth_known and not a.target_found and not heavy
                self._conflict_frames = (self._conflict_frames + 1
                                         if conflict and rel >= self.resume_score_ratio else 0)
                if self._low_frames >= self.lost_low_score_frames:
                    self.state = LOST
                    d = self._decision(False, False, False, ref, 'score low for too long')
                else:
                    if self.depth_reseed_frames and self._conflict_frames >= self.depth_reseed_frames:
                        reseed, self._conflict_frames = True, 0   # confident at a new depth: adopt it
                    update = (not prev_occluded and not heavy and not conflict
                              and rel >= self.update_score_ratio)
                    if update:
                        self._scores.append(score)
                    # a weak peak at another depth: the target did not move there, hold position
                    hold = conflict and rel < self.occlusion_score_ratio
                    reason = ('tracking' if update else 'tracking, model frozen ('
                              + ('after occlusion' if prev_occluded else 'occluder in box' if heavy
                                 else 'depth disagrees' if conflict else 'low score')
                              + (', holding position' if hold else '') + ')')
                    d = self._decision(True, not hold, update, ref, reason, reseed)
        else:
            resume, why = self._resume(rel, a, depth_known, occluder)
            if self.state == LOST and not resume and self.reacquire_frames:
                resume, reseed, why = self._reacquired(rel, a, depth_known, occluder)
            if resume:
                self.state, self.occluded_frames = TRACKING, 0
                self._low_frames = self._conflict_frames = self._reacquire = 0
                # DS-KCF: no model update on the frame after an occlusion
                d = self._decision(True, True, False, ref, why, reseed)
            else:
                reseed = False
                if self.state == OCCLUDED:
                    self.occluded_frames += 1
                    if self.occluded_frames > self.lost_after_frames:
                        self.state = LOST
                if self.state == OCCLUDED:
                    visible = self._visible(rel, a)
                    d = self._decision(visible, visible, False, ref, 'occluded')
                else:
                    d = self._decision(False, False, False, ref, 'lost: re-detecting')
        self._prev_occluded = self.state != TRACKING
        return d

    def _visible(self, rel: float, a: Optional[DepthAssessment]) -> bool:
        """Partly occluded target still seen: report its box (absent when fully covered)."""
        return (a is not None and a.evidence and a.target_found
                and rel >= self.visible_score_ratio)

    def _resume(self, rel, a, depth_known, occluder):
        """Leave OCCLUDED/LOST only when appearance AND depth agree."""
        if depth_known:
            if (rel >= self.resume_score_ratio and a.target_found
                    and occluder <= self.occluder_threshold):
                return True, 're-detected: score and depth agree'
            return False, ''
        if rel >= self.resume_score_ratio_no_depth:
            return True, 're-detected on appearance (no depth evidence)'
        return False, ''

    def _reacquired(self, rel, a, depth_known, occluder):
        """LOST for good otherwise: accept a candidate that stays plausible, at a steady depth,
        for reacquire_frames frames. Plausible = a strict score at any depth (the target moved
        in depth while hidden: the depth model re-seeds), or the target's own depth cluster as
        the nearest surface with a score above lost_score_ratio (the appearance changed while
        hidden, so the reference score is stale)."""
        at_target = (depth_known and a.target_found and a.consistent
                     and occluder <= self.occluder_threshold and rel >= self.lost_score_ratio)
        strict = a is not None and a.evidence and rel >= self.resume_score_ratio_no_depth
        if at_target or strict:
            same = (self._reacquire == 0 or abs(a.nearest_depth - self._reacquire_depth)
                    < max(self.match_std * a.nearest_std, self.min_tolerance))
            self._reacquire = self._reacquire + 1 if same else 1
            self._reacquire_depth = a.nearest_depth
        else:
            self._reacquire = 0
        if self._reacquire < self.reacquire_frames:
            return False, False, ''
        if at_target:
            return True, False, 'reacquired at the target depth (appearance changed)'
        return True, True, 'reacquired on appearance at a new depth'

    def _decision(self, report, commit, update, ref, reason, reseed=False) -> Decision:
        factor = {TRACKING: 1.0, OCCLUDED: self.occluded_search_factor,
                  LOST: self.lost_search_factor}[self.state]
        return Decision(self.state, report, commit, update, self.state != TRACKING, factor,
                        ref, reason, reseed)


def depth_scale_factor(reference_depth: float, current_depth: float,
                       previous: Optional[float] = None, smoothing: float = 1.0,
                       min_factor: float = 0.0, max_factor: float = math.inf) -> Optional[float]:
    """Scale of the target relative to the reference frame, s = z_ref / z (pinhole: size ∝ 1/z).

    With ``previous`` the factor is smoothed in the log domain:
    log s = (1 - smoothing) log previous + smoothing log(z_ref / z). Clamped to
    [min_factor, max_factor]. None when either depth is not a positive finite number.
    """
    if not (math.isfinite(reference_depth) and math.isfinite(current_depth)
            and reference_depth > 0 and current_depth > 0):
        return None
    log_s = math.log(reference_depth / current_depth)
    if previous is not None and previous > 0:
        log_s = (1.0 - smoothing) * math.log(previous) + smoothing * log_s
    return min(max(math.exp(log_s), min_factor), max_factor)


class DepthScale:
    """Depth-aided scale state: reference (depth, scale) and the smoothed factor."""

    def __init__(self, params=None):
        params = _params_or_default(params)
        p = params.depth_scale
        if p.mode not in ('off', 'replace', 'combine'):
            raise ValueError(f"depth_scale.mode must be off, replace or combine, got {p.mode!r}")
        self.mode = p.mode
        self.smoothing = float(p.smoothing)
        self.min_factor, self.max_factor = float(p.min_factor), float(p.max_factor)
        # combine: C-COT's own scale set (ccot.scale_step, ccot.number_of_scales), re-centred
        self.combine_step = float(params.ccot.scale_step)
        self.combine_scales = int(params.ccot.number_of_scales)
        self.reset()

    def reset(self) -> None:
        self.reference_depth: Optional[float] = None
        self.reference_scale = 1.0
        self.factor: Optional[float] = None

    def set_reference(self, depth: float, scale: float) -> None:
        self.reference_depth, self.reference_scale, self.factor = depth, float(scale), 1.0

    def observe(self, depth: float) -> None:
        """A new trusted target depth (m)."""
        if self.reference_depth is None:
            return
        f = depth_scale_factor(self.reference_depth, depth, self.factor, self.smoothing,
                               self.min_factor, self.max_factor)
        if f is not None:
            self.factor = f

    @property
    def scale(self) -> Optional[float]:
        """Depth-predicted target scale (reference_scale * factor), None when unknown or off."""
        if self.mode == 'off' or self.factor is None:
            return None
        return self.reference_scale * self.factor


def scale_search_factors(depth_scale: Optional[float], current_scale: float,
                         mode: str, step: float, n_scales: int) -> Optional[list[float]]:
    """Relative scale factors for ccot.detect (multipliers of the current scale).

    replace: the one factor that moves the scale to the depth prediction; combine: n_scales
    factors spaced by ``step`` around the depth prediction; None (C-COT's own scale set) when
    the mode is off or there is no depth prediction.
    """
    if mode == 'off' or depth_scale is None or current_scale <= 0:
        return None
    centre = depth_scale / current_scale
    if mode == 'replace':
        return [centre]
    half = (n_scales - 1) / 2.0
    return [centre * step ** (i - half) for i in range(n_scales)]


class OcclusionHandler:
    """The tracker's one entry point: depth model + state machine + depth-aided scale.

    ``initialize(depth, box, scale)`` on the first frame; per frame after ``ccot.detect``:
    ``step(depth, candidate_box, score, scale)`` where scale is C-COT's current scale.
    With ``occlusion.enabled`` false every frame is TRACKING, reported and trained (paper C-COT);
    the depth model still runs when depth scale is on.
    """

    def __init__(self, params=None):
        params = _params_or_default(params)
        self.enabled = bool(params.occlusion.enabled)
        self.depth_drift_speed = float(params.occlusion.depth_drift_speed)
        self.depth_drift_max = float(params.occlusion.depth_drift_max)
        self.depth_model = TargetDepthModel(params)
        self.machine = OcclusionStateMachine(params)
        self.depth_scale = DepthScale(params)

    @property
    def state(self) -> str:
        return self.machine.state

    def reset(self) -> None:
        self.depth_model.reset()
        self.machine.reset()
        self.depth_scale.reset()

    def _seed(self, depth_m, box, scale: float) -> DepthAssessment:
        a = self.depth_model.initialize(depth_m, box)
        if self.depth_model.has_depth:
            self.depth_scale.set_reference(self.depth_model.depth, scale)
        return a

    def initialize(self, depth_m, box, scale: float = 1.0) -> DepthAssessment:
        self.reset()
        return self._seed(depth_m, box, scale)

    def set_hidden_time(self, seconds: float) -> None:
        """Seconds since the target was last confirmed (0 while tracking): the depth match
        tolerates depth_drift_speed x that much change of the target's depth, up to
        depth_drift_max (a walking person or a moving hand-held camera changes it)."""
        self.depth_model.slack = min(max(seconds, 0.0) * self.depth_drift_speed,
                                     self.depth_drift_max)

    def scale_factors(self, current_scale: float) -> Optional[list[float]]:
        """Relative scale factors for the next ccot.detect (see scale_search_factors)."""
        ds = self.depth_scale
        return scale_search_factors(ds.scale, current_scale, ds.mode, ds.combine_step,
                                    ds.combine_scales)

    def depth_agrees(self, depth_m, box) -> tuple[bool, Optional[DepthAssessment]]:
        """Does the depth in candidate ``box`` show the target unoccluded? (False without a
        depth model or with occlusion handling off.) Also returns the assessment, for step()."""
        if not self.enabled or not self.depth_model.has_depth:
            return False, None
        a = self.depth_model.assess(depth_m, box)
        agrees = (a.evidence and a.target_found
                  and self.machine.occluder_evidence(a) <= self.machine.occluder_threshold)
        return agrees, a

    def step(self, depth_m, box, score: float, scale: float = 1.0,
             assessment: Optional[DepthAssessment] = None) -> Decision:
        """Assess the candidate ``box`` (x, y, w, h) with C-COT ``score``; returns the Decision.
        ``assessment``: the one depth_agrees() already made of this box."""
        need_depth = self.enabled or self.depth_scale.mode != 'off'
        a = assessment
        if a is None and need_depth:
            a = self.depth_model.assess(depth_m, box)
        was_hidden = self.machine.state != TRACKING
        if self.enabled:
            d = self.machine.step(score, a)
        else:
            d = Decision(TRACKING, True, True, True, False, 1.0, float(score),
                         'occlusion handling disabled')
        resumed = self.enabled and was_hidden and d.state == TRACKING
        if a is not None:
            if d.reseed_depth:
                a = self._seed(depth_m, box, scale)
            elif resumed:
                self.depth_model.adopt(a)
                if self.depth_model.has_depth:
                    self.depth_scale.observe(self.depth_model.depth)
            elif d.update_model or not self.enabled:
                had_depth = self.depth_model.has_depth
                if self.depth_model.update(a):
                    if had_depth:
                        self.depth_scale.observe(self.depth_model.depth)
                    else:  # depth appeared only now: reference for the scale is this frame
                        self.depth_scale.set_reference(self.depth_model.depth, scale)
        return Decision(d.state, d.report_box, d.commit, d.update_model, d.redetect,
                        d.search_factor, d.reference_score, d.reason, d.reseed_depth,
                        self.depth_scale.scale, a)
