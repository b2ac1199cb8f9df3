"""The slack the validator allows: what counts as equal."""

#: positions closer than this (m) count as equal (plans round their numbers)
POSE_TOL = 1e-6
#: headings closer than this (deg) count as equal
ANGLE_TOL = 1e-6
#: times closer than this (s) count as equal
TIME_TOL = 1e-6
#: slack on containment in the floor rectangle (m)
FLOOR_TOL = 1e-9
#: relative and absolute slack on speed and turn-rate limits
RATE_REL_TOL = 1e-6
RATE_ABS_TOL = 1e-9
