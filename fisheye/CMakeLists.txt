# fisheye/: cube faces to domemaster (issue [dome-output]).
