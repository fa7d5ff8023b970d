"""wmm-assist: a wheeled mobile manipulator (mecanum base + Kinova Gen3) that assists older adults.

Notation (used throughout, SI units):

- q = [x, y, theta, q_1 .. q_7]: generalised coordinates (base pose in the world, arm joints), m and rad.
- v = [v_p (4 wheel rates, rad/s), v_m (7 arm joint rates, rad/s)]: the velocity input, shape (11,).
- J(q) = [J_b G, J_m]: WMM Jacobian, shape (6, 11), world frame, linear rows first.
- Wrenches are those a person (or payload) applies to the robot, in the named frame; z is up.

Sub-packages: ``robot`` (model, kinematics, force capability), ``control`` (admittance),
``learning`` (DMP, GMM, GMR, stiffness), ``tasks`` (walker, co-manipulation), ``sim`` (MuJoCo lab
and simulated people), ``experiments`` (Section 7), ``report``, ``io`` (recordings, bags, configs).
"""

__version__ = "0.8.1"
