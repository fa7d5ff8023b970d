"""Learning from demonstration: DMPs and gait learning (eqs 10-22, Algorithms 1-2), GMM by EM
(eqs 23-24), virtual-spring stiffness (eqs 25-26) and GMR (eq 27)."""

from .dmp.cooperative import CoopDmpOutput, CoopDmpParams, CooperativeDmp
from .dmp.dmp import (
    Dmp,
    DmpParams,
    default_basis,
    design_matrix,
    fit_weights,
    forcing_targets,
    phase,
)
from .dmp.gait import (
    GaitParams,
    GaitSegmentation,
    SegmentParams,
    estimate_period,
    learn_gait,
    segment_gaits,
)
from .dmp.gait_model import GaitModel
from .mixture.gmm import GaussianMixture, GMMParams, fit_gmm, kmeans, select_n_components
from .mixture.gmr import GMR, MarginalWeights
from .mixture.springs import StiffnessParams, VirtualSpringModel, fit_stiffness, spring_features

__all__ = [
    "CoopDmpOutput",
    "CoopDmpParams",
    "CooperativeDmp",
    "Dmp",
    "DmpParams",
    "GaitModel",
    "GaitParams",
    "GaitSegmentation",
    "SegmentParams",
    "default_basis",
    "design_matrix",
    "estimate_period",
    "fit_weights",
    "forcing_targets",
    "learn_gait",
    "phase",
    "segment_gaits",
    "GMR",
    "GMMParams",
    "GaussianMixture",
    "MarginalWeights",
    "StiffnessParams",
    "VirtualSpringModel",
    "fit_gmm",
    "fit_stiffness",
    "kmeans",
    "select_n_components",
    "spring_features",
]
