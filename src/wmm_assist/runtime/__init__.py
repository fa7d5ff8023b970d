"""The control loop that drives any robot behind :class:`wmm_assist.core.types.Robot`."""
