# Position (pixels) and orientation (radians) in an image.
vision_msgs/Point2D position
float64 theta
