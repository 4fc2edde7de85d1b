# A set of transforms (the type of /tf and /tf_static).
geometry_msgs/TransformStamped[] transforms
