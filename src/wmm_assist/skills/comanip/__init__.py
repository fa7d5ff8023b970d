"""Heavy-object co-manipulation by learning from demonstration (paper Secs 6 and 7.3).

The parts of one task:

- :class:`ComanipController` -- the whole-body task-space controller (100 Hz). Position
  compliance by the eq-3 admittance, orientation held by :class:`OrientationHold`, and
  ``v = J^+ x_dot + (I - J^+ J) v_N`` (eq 6, ``r = 6``; ``W = I_11`` with the wheels counted by
  rim speed, see :class:`ControlParams`) with the force-capability null-space velocity of eq 9
  when ``null_space=True`` plus a posture term. Demonstration mode (``skill=None``): 3-D
  admittance driven by the measured force minus the static load (the load a support surface
  takes, see :class:`ControlParams`). Reproduction mode (``skill`` a :class:`ComanipModel`): each
  step follows its learned convergent dynamical system (LPV-DS, :mod:`wmm_assist.learning.ds`)
  retargeted to the step's target, with the z admittance of the payload-compensated force as
  compliance in lift and lower; a step switches when its target is reached (distance over the
  step's length), timeout / table contact are logged fallbacks.
- :func:`split_demonstration` -- automatic lift / carry / lower split of a recording.
- :func:`learn_from_recordings` -> :class:`ComanipModel` -- GMMs per step (eqs 23-24), the
  virtual-spring stiffness of lift and lower (eqs 25-26, from the payload-compensated F/T
  wrench), GMR for the carry (eq 27), one LPV-DS per step, targets, step lengths, the object's
  mass; saved/loaded as kind ``"comanip-model"`` (version 2).

Frames: world, z up. Positions in the models are displacements from the step's start point (m).
Forces: the force applied to the robot, N.

Modules: :mod:`.params` (controller and reproduction parameters), :mod:`.steps` (the lift /
carry / lower split), :mod:`.model` (the learned skill and its file), :mod:`.learner` (learning
it from demonstrations), :mod:`.controller` (the whole-body controller).
"""

from .controller import ComanipController
from .learner import LearnParams, learn_from_recordings, step_data
from .model import MODEL_KIND, MODEL_VERSION, ComanipModel, spring_weights
from .params import ControlParams, ReproductionParams
from .steps import STEPS, SplitParams, StepSplit, split_demonstration

__all__ = [
    "MODEL_KIND",
    "MODEL_VERSION",
    "STEPS",
    "ComanipController",
    "ComanipModel",
    "ControlParams",
    "LearnParams",
    "ReproductionParams",
    "SplitParams",
    "StepSplit",
    "learn_from_recordings",
    "spring_weights",
    "split_demonstration",
    "step_data",
]
