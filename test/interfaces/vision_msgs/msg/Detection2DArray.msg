# All detections of one image (header of that image).
std_msgs/Header header
Detection2D[] detections
