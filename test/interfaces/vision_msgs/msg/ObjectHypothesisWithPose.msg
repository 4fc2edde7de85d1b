# A hypothesis with the object's pose in the sensor frame.
ObjectHypothesis hypothesis
geometry_msgs/PoseWithCovariance pose
