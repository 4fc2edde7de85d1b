source: piv
repository: luislopes1997/TrackingMovingObjects_PIV
commit: c2d851f1089c38263759f27bd699c944b609cd89
licence: none stated in the repository
fps: 2.0
camera_model: Asus Xtion (cameraparametersAsus.mat), depth registered to colour by real_set
folder: images2
camera: 2
target: a face partly visible at the left border, very close to the camera, leaving after frame 6
frames: [2, 3, 4, 5, 6, 7, 8]
