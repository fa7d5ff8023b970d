"""Robots behind the :class:`wmm_assist.core.types.Robot` protocol: ``sim`` (the MuJoCo lab)."""
