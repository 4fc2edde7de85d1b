# A box in an image: its centre (pixels, with an orientation) and its size (pixels).
vision_msgs/Pose2D center
float64 size_x
float64 size_y
