source: piv
repository: luislopes1997/TrackingMovingObjects_PIV
commit: c2d851f1089c38263759f27bd699c944b609cd89
licence: none stated in the repository
fps: 2.0
camera_model: Asus Xtion (cameraparametersAsus.mat), depth registered to colour by real_set
folder: images2
camera: 1
target: the man in the dark green jumper, walking right to left past seated students and out through
  the door
frames: [15, 16, 17, 18, 19, 20]
