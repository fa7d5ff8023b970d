"""Skills: what the robot does for a person, composed from control, learning, robot and safety.
They see a robot only as :class:`wmm_assist.core.types.RobotState` in and
:class:`wmm_assist.core.types.Command` out, never the simulator."""
