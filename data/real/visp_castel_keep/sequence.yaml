source: visp
package: visp-images-data
version: 3.5.0-1 (Debian)
licence: GPL-2 (Inria, debian/copyright)
fps: 30.0
depth_scale: 0.000124986647
camera_model: Intel RealSense SR300 (chateau.xml, chateau_depth.xml, depth_M_color.txt), depth registered
  to colour by real_set
target: the square keep (dark block, right) of the castle model; hand-held camera
frames: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29]
