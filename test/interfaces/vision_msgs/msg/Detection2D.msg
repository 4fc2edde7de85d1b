# One detection in an image: hypotheses, box, and the id of the tracked object.
std_msgs/Header header
ObjectHypothesisWithPose[] results
BoundingBox2D bbox
string id
