# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Depth segmentation of the target region (ROS-free).

The target is the connected region of its depth around the predicted position (DS-KCF's depth
segmentation, Camplani et al. BMVC 2015; the depth masks of CSR-DCF-RGBD++ and OTR, Kart et
al. 2018 / 2019), bounded by

- depth discontinuities (neighbours whose depth differs by more than a jump that grows with z;
  small holes, which structured light leaves along every edge, are bridged first),
- a depth band around the target depth model (its depth and std),
- the floor plane (gravity and floor height as HHA estimates them: ``floor.py``),
- every other support plane around the target (a table top, a shelf board, the wall just
  behind: ``planes.py``), and
- the image border.

:meth:`DepthSegmenter.segment` (``segmenter.py``) returns the mask, its box and a confidence
(agreement of the mask's depth with the depth model and of its extent with a reference box);
:meth:`DepthSegmenter.blend` mixes the mask's extent into the filter's box, width and height
independently, falling back to the filter box when depth is missing or the segment implausible.
Two regions that touch at the same depth (people side by side) form one component; it is
separated by appearance, the columns / rows whose colours are the background's being trimmed
(``colour.py``), and cut along the weakest column / row near the predicted box where it
outgrows that box by more than a frame's growth (:func:`cut_to_box`). A box with too little
measured depth (structured light leaves dark or oblique surfaces blank) gives no segment: the
region would follow the holes, not the target. A segment only changes the reported box of a
non-rigid target (``rigidity.py``).

Work is done on the region of interest subsampled (nearest neighbour: no mixing across edges) to
about ``segmentation.work_pixels``; boxes are therefore accurate to about that step.
Boxes are (x, y, w, h), pixel i spanning [i, i + 1), as everywhere in the package.
"""
from .colour import ColourModel, trim_by_colour
from .floor import estimate_floor, FloorPlane
from .planes import support_planes, SupportPlanes
from .rigidity import Rigidity
from .segmenter import cut_to_box, DepthSegmenter, Segment

__all__ = ['ColourModel', 'cut_to_box', 'DepthSegmenter', 'estimate_floor', 'FloorPlane',
           'Rigidity', 'Segment', 'support_planes', 'SupportPlanes', 'trim_by_colour']
