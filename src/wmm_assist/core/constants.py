"""Physical constants shared by the models, the simulated people and the metrics."""

#: Standard gravity used everywhere in the project (m/s^2): the simulator's, the people's and the
#: metrics' weights agree only if they use the same value.
GRAVITY = 9.81
