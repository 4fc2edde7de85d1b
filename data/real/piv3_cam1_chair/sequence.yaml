source: piv
repository: luislopes1997/TrackingMovingObjects_PIV
commit: c2d851f1089c38263759f27bd699c944b609cd89
licence: none stated in the repository
fps: 2.0
camera_model: Asus Xtion (cameraparametersAsus.mat), depth registered to colour by real_set
folder: images3
camera: 1
target: the red office chair in front (static camera and target; only lighting and sensor noise change)
frames: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]
