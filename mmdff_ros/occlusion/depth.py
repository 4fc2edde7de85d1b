# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The target's depth model (DS-KCF, Camplani et al. BMVC 2015): segmentation and assessment.

A depth histogram of the (enlarged) box, its peaks, a 1-D k-means seeded by the peaks; the target
is the nearest significant cluster (on the first frame: of those present in the box centre).
``assess`` says where the target's depth is in a candidate box and what fraction ``p`` of the
box lies nearer than the target (an occluder). The depth noise model sigma(z) lives here
(:func:`depth_noise_std`) and nowhere else.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np

from ..frame import box_center, check_depth, validate_box
from ..params import Params, params_or_default

_KMEANS_MAX_ITER = 50
_KMEANS_TOL_M = 1e-4        # k-means stops when no centre moves more than 0.1 mm
_MIN_VALID_PIXELS = 10      # fewer valid depth samples than this is no evidence at all
_MIN_BIN_M = 0.001          # histogram bins never narrower than 1 mm (depth is mm-quantised)


def depth_noise_std(z_m, coefficients) -> np.ndarray:
    """
    Kinect axial noise (m) at depth z (m); ``coefficients`` (a, b, c): occlusion.noise_model.

    Floating-point input keeps its precision (the generator adds float32 noise), anything else
    is computed in float64.
    """
    a, b, c = coefficients
    z_m = np.asarray(z_m)
    if not np.issubdtype(z_m.dtype, np.floating):
        z_m = z_m.astype(np.float64)
    z_mm = z_m * 1000.0
    # DS-KCF noise model (Camplani et al. 2013): sigma(z) = a + b z + c z^2, z and sigma in mm
    return (a + b * z_mm + c * z_mm ** 2) / 1000.0


def _find_peaks(hist: np.ndarray, min_height: float, min_distance: int) -> np.ndarray:
    """Find local maxima >= min_height, min_distance bins apart or more (indices, best first)."""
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
    """
    Histogram + peaks + 1-D k-means seeded by the peaks (DS-KCF fast depth segmentation).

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
    """
    What the depth inside a candidate box says about the target.

    evidence: enough valid depth in the box to judge
      (valid_fraction >= occlusion.min_valid_fraction).
    target_depth / target_std (m): the target cluster found in this box; the stored model values
      when the target cluster is not found; NaN when there is no model and no evidence.
    target_found: a significant cluster lies at the stored target depth (within tolerance).
    consistent: the NEAREST significant cluster lies within the update tolerance of the stored
      depth (DS-KCF's condition to update the model; True for a model without depth yet, so the
      first valid frame seeds it); the target is then the cluster closest to that depth.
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


class TargetDepthModel:
    """
    DS-KCF target depth distribution: stored depth/std of the target cluster.

    ``initialize`` takes the nearest significant cluster of the box; ``assess`` is read-only;
    ``update(assessment)`` adopts the assessed cluster only when it is ``consistent``.
    """

    def __init__(self, params: Optional[Params] = None):
        self.update_params(params_or_default(params))
        self.reset()

    def update_params(self, params: Params) -> None:
        """Take new settings (``occlusion.*``) between frames; the stored depth stays."""
        p = params.occlusion
        self.box_enlarge = float(p.box_enlarge)
        self.depth_min = float(p.depth_min)
        self.depth_max = float(p.depth_max)
        self.max_samples = int(p.max_samples)
        self.init_bin_width = float(p.init_bin_width)
        self.noise_model = tuple(float(v) for v in p.noise_model)
        self.noise_bin_factor = float(p.noise_bin_factor)
        self.still_noise_factor = float(p.still_noise_factor)
        self.min_peak_height = float(p.min_peak_height)
        self.min_peak_distance = int(p.min_peak_distance)
        self.min_region_fraction = float(p.min_region_fraction)
        self.min_valid_fraction = float(p.min_valid_fraction)
        self.update_std = float(p.update_std)
        self.match_std = float(p.match_std)
        self.occluder_std = float(p.occluder_std)
        self.min_tolerance = float(p.min_tolerance)
        self.init_centre_fraction = float(p.init_centre_fraction)
        self.depth_prediction_max = float(p.depth_prediction_max)

    def reset(self) -> None:
        self.depth: Optional[float] = None   # m; None until a frame with valid depth
        self.std: Optional[float] = None     # m
        self.velocity = 0.0                  # m/s, running average of the depth's changes
        self.stamp: Optional[float] = None   # s: stamp of the frame the depth is from
        self.reference_valid_fraction = 0.0
        self.now: Optional[float] = None     # s: stamp of the frame being assessed

    def begin(self, stamp: float) -> None:
        """Assess the frame stamped ``stamp`` (s) next: the prediction looks this far ahead."""
        self.now = float(stamp)

    @property
    def age(self) -> float:
        """Seconds from the stored depth to this frame (0 without stamps)."""
        if self.stamp is None or self.now is None:
            return 0.0
        return max(self.now - self.stamp, 0.0)

    def _ahead(self) -> float:
        return min(self.age, self.depth_prediction_max)

    @property
    def has_depth(self) -> bool:
        return self.depth is not None

    def _window(self, shape: tuple[int, int], box):
        """
        Slices of the enlarged (validated) box clipped to the image, strided to max_samples.

        Also returns the part of the box inside the image; the slices are None when none is.
        """
        x, y, w, h = box
        ex, ey = 0.5 * self.box_enlarge * w, 0.5 * self.box_enlarge * h
        H, W = shape
        x0, y0 = max(0, int(math.floor(x - ex))), max(0, int(math.floor(y - ey)))
        x1, y1 = min(W, int(math.ceil(x + w + ex))), min(H, int(math.ceil(y + h + ey)))
        ix0, iy0 = max(0.0, x), max(0.0, y)
        inside = max(0.0, min(W, x + w) - ix0) * max(0.0, min(H, y + h) - iy0) / (w * h)
        if x1 <= x0 or y1 <= y0:
            return None, inside
        stride = max(1, int(math.ceil(math.sqrt((x1 - x0) * (y1 - y0) / self.max_samples))))
        return (slice(y0, y1, stride), slice(x0, x1, stride)), inside

    def _valid(self, roi: np.ndarray) -> np.ndarray:
        with np.errstate(invalid='ignore'):
            return np.isfinite(roi) & (roi >= self.depth_min) & (roi <= self.depth_max)

    def _samples(self, depth_m, box):
        """
        Sample the valid depths of the enlarged box clipped to the image (strided to max_samples).

        Returns them with the number of samples (valid or not), the part of the box inside the
        image, and which valid samples lie in the central init_centre_fraction of the box.
        """
        depth_m = check_depth(depth_m)
        x, y, w, h = box = validate_box(box, min_size=0.0)
        window, inside = self._window(depth_m.shape, box)
        if window is None:
            return np.empty(0, np.float64), 0, inside, np.empty(0, bool)
        rows, cols = window
        roi = np.asarray(depth_m[window], dtype=np.float64)
        valid = self._valid(roi)
        cx, cy = box_center(box)
        dx = np.arange(cols.start, cols.stop, cols.step) - cx
        dy = np.arange(rows.start, rows.stop, rows.step) - cy
        half = 0.5 * self.init_centre_fraction
        central = (np.abs(dy)[:, None] <= half * h) & (np.abs(dx)[None, :] <= half * w)
        return roi[valid], roi.size, inside, central[valid]

    def _significant(self, clusters: DepthClusters, n_samples: int) -> np.ndarray:
        """Select clusters of at least min_region_fraction of the box (all if none is); indices."""
        big = np.flatnonzero(clusters.masses >= self.min_region_fraction * n_samples)
        return big if len(big) else np.flatnonzero(clusters.masses > 0)

    def _cluster_std(self, clusters: DepthClusters, i: int) -> float:
        # DS-KCF: std floored at 2.5 sigma(z) so a flat target does not get a vanishing tolerance
        noise = float(depth_noise_std(clusters.centres[i], self.noise_model))
        return max(self.noise_bin_factor * noise, float(clusters.stds[i]))

    def _tolerance(self, k: float, slack: float) -> float:
        return max(k * self.std, self.min_tolerance) + slack

    def _distance(self, centres):
        """
        Measure the distance to the stored depth or its constant-velocity prediction, the nearer.

        With the prediction, fast approach/retreat (hand-held camera) stays consistent; it
        runs on the stamps, so frames the node skipped widen the step it expects.
        """
        centres = np.asarray(centres)
        return np.minimum(np.abs(centres - self.depth),
                          np.abs(centres - (self.depth + self.velocity * self._ahead())))

    def assess(self, depth_m, box, slack: float = 0.0) -> DepthAssessment:
        """
        Read-only: where is the target's depth in this box, how much of the box occludes it.

        ``slack`` (m) widens every depth tolerance: the target may have moved in depth while
        it was hidden (the re-detector's depth slack).
        """
        z, n_samples, inside, central = self._samples(depth_m, box)
        valid_fraction = len(z) / n_samples if n_samples else 0.0
        hole = max(0.0, self.reference_valid_fraction - valid_fraction) if self.has_depth else 0.0
        nan = float('nan')
        if len(z) < _MIN_VALID_PIXELS or valid_fraction < self.min_valid_fraction:
            return DepthAssessment(
                evidence=False, target_depth=self.depth if self.has_depth else nan,
                target_std=self.std if self.has_depth else nan, target_found=False,
                consistent=False, target_fraction=0.0, occluder_fraction=0.0,
                valid_fraction=valid_fraction, hole_fraction=hole, inside_fraction=inside,
                nearest_depth=nan, nearest_std=nan)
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
        target, consistent = self._target_cluster(clusters, sig, nearest, slack)
        if target is None:
            t_depth, t_std, t_frac = self.depth, self.std, 0.0
            outside_target = np.ones(len(z), bool)
        else:
            t_depth, t_std = float(clusters.centres[target]), self._cluster_std(clusters, target)
            t_frac = float(clusters.masses[target]) / n_samples
            outside_target = clusters.labels != target
        # DS-KCF occluder fraction p: nearer than the target by 1.5 std, not the target cluster
        p = float(np.count_nonzero(outside_target & (z < t_depth - self.occluder_std * t_std)))
        return DepthAssessment(
            evidence=True, target_depth=t_depth, target_std=t_std,
            target_found=target is not None, consistent=consistent, target_fraction=t_frac,
            occluder_fraction=p / n_samples, valid_fraction=valid_fraction, hole_fraction=hole,
            inside_fraction=inside, nearest_depth=nearest_depth, nearest_std=nearest_std)

    def _target_cluster(self, clusters: DepthClusters, sig: np.ndarray, nearest: int,
                        slack: float) -> tuple[Optional[int], bool]:
        """
        Find the target's cluster among the significant ones (None: not found).

        Also returns whether it is the nearest (``consistent``; always so without a stored depth).
        """
        if not self.has_depth:
            return nearest, True
        # the cluster closest to the stored depth (or its prediction)
        closest = int(sig[np.argmin(self._distance(clusters.centres[sig]))])
        if float(self._distance(clusters.centres[nearest])) < self._tolerance(self.update_std,
                                                                              slack):
            # a nearer cluster within the tolerance is not the target when another one lies
            # closer to its depth: the floor tolerance (0.1 m) spans an object in front of a
            # small target (a block before a model tower, 0.11 m nearer)
            return closest, True
        # occluder in front, or the target moved
        near_old = (float(self._distance(clusters.centres[closest]))
                    < self._tolerance(self.match_std, slack))
        return (closest if near_old else None), False

    def unchanged_fraction(self, depth_m, previous_m, box) -> float:
        """
        Fraction of ``box`` whose depth is the same as in ``previous_m`` (the last frame's).

        The same: within still_noise_factor x sigma(z), over the samples valid in both frames;
        0 when fewer than min_valid_fraction of the box are (no evidence that nothing moved).
        """
        depth_m, previous_m = check_depth(depth_m), check_depth(previous_m)
        window, _ = self._window(depth_m.shape, validate_box(box, min_size=0.0))
        if window is None or previous_m.shape != depth_m.shape:
            return 0.0
        now, before = (np.asarray(d[window], dtype=np.float64) for d in (depth_m, previous_m))
        valid = self._valid(now) & self._valid(before)
        n = int(np.count_nonzero(valid))
        if n < _MIN_VALID_PIXELS or n < self.min_valid_fraction * now.size:
            return 0.0
        z = now[valid]
        same = np.abs(z - before[valid]) <= self.still_noise_factor * depth_noise_std(
            z, self.noise_model)
        return float(np.count_nonzero(same)) / n

    def initialize(self, depth_m, box) -> DepthAssessment:
        """Forget the model and take the nearest significant cluster of ``box``."""
        now = self.now   # this frame's stamp (begin) stays
        self.reset()
        self.now = now
        assessment = self.assess(depth_m, box)
        self.update(assessment)
        return assessment

    def update(self, assessment: DepthAssessment) -> bool:
        """Adopt the target cluster's depth if the assessment is consistent; True if adopted."""
        if not (assessment.evidence and assessment.consistent):
            return False
        dt = self._ahead()
        if self.has_depth and dt > 0:
            change = assessment.target_depth - self.depth
            self.velocity = 0.5 * (self.velocity + change / dt)
        self.depth, self.std = assessment.target_depth, assessment.target_std
        self.stamp = self.now
        self.reference_valid_fraction = assessment.valid_fraction
        return True

    def adopt(self, assessment: DepthAssessment) -> None:
        """
        Adopt the depth of a target re-detected after a gap.

        The target cluster found (within the slack) is the target's depth now; the old depth
        velocity means nothing across the gap.
        """
        if assessment.evidence and assessment.target_found:
            self.depth, self.std = assessment.target_depth, assessment.target_std
            self.velocity, self.stamp = 0.0, self.now
