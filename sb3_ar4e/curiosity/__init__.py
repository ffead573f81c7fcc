"""Curiosity modules: AR4E and the ICM baseline, behind one interface."""

from sb3_ar4e.curiosity.ar4e import LOSS_ROWS, AR4EModule, parse_loss_row
from sb3_ar4e.curiosity.base import CuriosityModule
from sb3_ar4e.curiosity.icm import ICMModule
from sb3_ar4e.curiosity.landmarks import ReachabilityLandmarks
from sb3_ar4e.curiosity.lifelong import EpisodicAndLifelong, RandomNetworkDistillation
from sb3_ar4e.curiosity.loss import CuriosityLoss
from sb3_ar4e.curiosity.methods import CURIOSITY_METHODS, build_curiosity_module
from sb3_ar4e.curiosity.novelty import EpisodicNovelty, make_episodic_novelty
from sb3_ar4e.curiosity.reachability import EpisodicReachability, ReachabilityNetwork

__all__ = [
    "CURIOSITY_METHODS",
    "LOSS_ROWS",
    "AR4EModule",
    "CuriosityLoss",
    "CuriosityModule",
    "EpisodicAndLifelong",
    "EpisodicNovelty",
    "EpisodicReachability",
    "ICMModule",
    "RandomNetworkDistillation",
    "ReachabilityLandmarks",
    "ReachabilityNetwork",
    "build_curiosity_module",
    "make_episodic_novelty",
    "parse_loss_row",
]
