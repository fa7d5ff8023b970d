"""Dynamic movement primitives for walking: the discrete DMP with LWR (eqs 10-14, 20-22), gait
segmentation (Algorithm 1), the gait model file, the cooperative DMP (eqs 15-19, Algorithm 2)
and its gait-phase synchronisation (an O(1) sliding-window fit)."""
