# A class label and the detector's score for it.
string class_id
float64 score
