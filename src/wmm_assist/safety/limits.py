"""Safety constants shared by the skills and the backends."""

#: Emergency (protective-stop) deceleration of the base, straight line (m/s^2), OURS: a typical
#: braking deceleration of a mecanum base on indoor floors, against the normal 1 m/s^2 comfort
#: limit.
EMERGENCY_DECEL = 3.0
