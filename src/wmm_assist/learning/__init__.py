"""Learning from demonstration: DMPs and gait learning (eqs 10-22, Algorithms 1-2), GMM by EM
(eqs 23-24), virtual-spring stiffness (eqs 25-26) and GMR (eq 27)."""

from .dmp.canonical import ExponentialPhase, SigmoidPhase, canonical_system
from .dmp.cooperative import CoopDmpOutput, CoopDmpParams, CooperativeDmp
from .dmp.dmp import Dmp, DmpParams, ForcingTerm, default_basis, design_matrix, phase
from .dmp.fit import fit_weights, forcing_targets
from .dmp.gait import (
    GaitParams,
    GaitSegmentation,
    SegmentParams,
    estimate_period,
    learn_gait,
    segment_gaits,
)
from .dmp.gait_model import GaitModel
from .dmp.phase_sync import PhaseSync, PhaseSyncParams
from .dmp.transformation import TransformationSystem
from .mixture.gaussian_mixture import GaussianMixture
from .mixture.gmm import GMMParams, fit_gmm, select_n_components
from .mixture.gmr import GMR, MarginalWeights
from .mixture.kmeans import kmeans
from .mixture.springs import StiffnessParams, VirtualSpringModel, fit_stiffness, spring_features

__all__ = [
    "CoopDmpOutput",
    "CoopDmpParams",
    "CooperativeDmp",
    "Dmp",
    "DmpParams",
    "ExponentialPhase",
    "ForcingTerm",
    "GaitModel",
    "GaitParams",
    "GaitSegmentation",
    "PhaseSync",
    "PhaseSyncParams",
    "SegmentParams",
    "SigmoidPhase",
    "TransformationSystem",
    "canonical_system",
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
