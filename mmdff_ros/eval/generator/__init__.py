# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Rendered RGB-D sequences with exact ground truth (ROS-free).

A pinhole camera (1.3 m above the floor, pitched 12 degrees down, f = 550 px at 640 x 480) looks
into a closed room (floor, ceiling, three walls: gravity and height are meaningful for HHA) with
static clutter boxes. The target is a textured cuboid moving in 3-D; every surface is ray-cast per
pixel, so colour and depth agree exactly. Each attribute is one named scenario (``ATTRIBUTES``).

Depth is made Kinect-like: Gaussian noise with the DS-KCF noise model sigma(z) of the parameters
(``occlusion.noise_model``, the model the tracker's depth segmentation assumes), holes at depth
discontinuities and in the projector shadow left of near objects, random dropouts, NaN outside the
valid range [0.5, 4.5] m, and quantisation to millimetres.

Ground truth (the definition every test and metric here relies on): the box is the bounding box of
the target's full projected silhouette (convex hull of its 8 projected corners, exact for a
cuboid), clipped to the image, in the (x, y, w, h) top-left convention where pixel (i, j) spans
[i, i+1) x [j, j+1). It is ``None`` while less than ``MIN_VISIBLE_FRACTION`` of the silhouette area
is visible in the image (fully occluded or out of view).

The people scenes (``PEOPLE_ATTRIBUTES``) differ: a static camera 2.4 m high, pitched 30 degrees
down (floor and back wall in view), 15-20 fps stamps (``SCENE_FPS``), and an articulated walker
as the target (torso, head, swinging legs and arms: six cuboids, ``person_parts``). Their ground
truth is the target's visible extent: the box of its visible pixels (what a person annotating a
partly hidden person draws), None below ``MIN_VISIBLE_FRACTION`` of its full silhouette.

Modules: :mod:`.scene` (constants, :class:`Cuboid`, :class:`Scene`), :mod:`.render` (textures, the
ray caster), :mod:`.sensor` (Kinect-like depth, colour noise), :mod:`.truth` (ground truth), the
scene families :mod:`.objects`, :mod:`.support` and :mod:`.people`, and :mod:`.sequence`
(:func:`generate_sequence`, the VOT-RGBD writer, ``generate_sequences``).
"""
from .people import _clothes, HIGH_CAMERA, N_PARTS, person_parts, Walker
from .render import _room_textures, make_texture, Renderer
from .scene import camera_rotation, Cuboid, GeneratorError, MIN_VISIBLE_FRACTION, Scene, \
    SCENE_FPS
from .sensor import motion_blur_kernel, sensor_colour, sensor_depth
from .sequence import ATTRIBUTES, default_intrinsics, EXTRA_ATTRIBUTES, generate_sequence, \
    GeneratedSequence, main, NEAR_PEOPLE_ATTRIBUTES, PEOPLE_ATTRIBUTES, \
    REAL_FAILURE_ATTRIBUTES, SUPPORT_ATTRIBUTES, WALKER_ATTRIBUTES, write_vot_rgbd
from .truth import ground_truth, visible_extent

# _clothes and _room_textures too: test_segmentation builds a people scene from the parts.
__all__ = ['_clothes', '_room_textures', 'ATTRIBUTES', 'camera_rotation', 'Cuboid',
           'default_intrinsics', 'EXTRA_ATTRIBUTES', 'generate_sequence', 'GeneratedSequence',
           'GeneratorError', 'ground_truth', 'HIGH_CAMERA', 'main', 'make_texture',
           'MIN_VISIBLE_FRACTION', 'motion_blur_kernel', 'N_PARTS', 'NEAR_PEOPLE_ATTRIBUTES',
           'PEOPLE_ATTRIBUTES', 'person_parts', 'REAL_FAILURE_ATTRIBUTES', 'Renderer', 'Scene',
           'SCENE_FPS', 'sensor_colour', 'sensor_depth', 'SUPPORT_ATTRIBUTES', 'visible_extent',
           'Walker', 'WALKER_ATTRIBUTES', 'write_vot_rgbd']
