"""The simulated people: the walker user, the demonstrator and the co-carrier, their plans and
timelines."""
