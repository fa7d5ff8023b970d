"""Dynamic movement primitives for walking.

``canonical`` (the phase: eqs 12, 19), ``transformation`` (eqs 10-11 and their integrator),
``dmp`` (the forcing term, eqs 13-14, and the discrete DMP), ``fit`` (its weights, eqs 20-22),
``gait`` and ``gait_model`` (Algorithm 1 and the learned gait's file), ``cooperative`` (eqs 15-18,
Algorithm 2), ``phase_sync`` (gait-phase synchronisation of the cloned gait, on the O(1)
sliding-window fit of ``sliding_fit``)."""
