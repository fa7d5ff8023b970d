"""Safety constants shared by the skills and the backends."""

#: Emergency (protective-stop) deceleration of the base, straight line (m/s^2), OURS: the braking
#: a walker needs so that a falling user finds it standing still within 0.1 s of the fall being
#: detected at the 0.6 m/s top speed of the people it serves (0.6 / 6.5 = 0.092 s, and a
#: control tick). It is a requirement on the base, inside two physical limits: traction
#: (mu g = 6.9 m/s^2 for an assumed rubber-on-floor friction coefficient mu = 0.7; check it on
#: the real floor) and tip-over (:mod:`wmm_assist.robot.tipping`: 7.96 m/s^2 forward in the
#: walker pose, 1.22 times this; the simulated base lowers the stop to the tip-over
#: deceleration of the present pose and payload over its margin). The
#: normal comfort limit is 1 m/s^2. A base that brakes less hard is set with
#: ``SimRobot(emergency_decel=...)`` / ``WalkerDmpOptions(emergency_decel=...)``, and then the
#: reaction time is about its top speed over that deceleration.
EMERGENCY_DECEL = 6.5
