source: piv
repository: luislopes1997/TrackingMovingObjects_PIV
commit: c2d851f1089c38263759f27bd699c944b609cd89
licence: none stated in the repository
fps: 2.0
camera_model: Asus Xtion (cameraparametersAsus.mat), depth registered to colour by real_set
folder: images2
camera: 2
target: 'the same man seen by the second camera: his head at the bottom border, then walking away to
  the door and out'
frames: [11, 12, 13, 14, 15, 16, 17, 18, 19, 20]
