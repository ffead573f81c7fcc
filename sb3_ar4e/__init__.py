"""sb3-ar4e: AR4E curiosity (Oh & Cavallaro) and the ICM baseline for Stable-Baselines3."""

from sb3_ar4e import envs
from sb3_ar4e.callback import AR4ECallback
from sb3_ar4e.curiosity import LOSS_ROWS, AR4EModule, CuriosityModule, ICMModule
from sb3_ar4e.networks import (
    ActionRepresentationModule,
    StateTransitionNetwork,
    UniverseHead,
    UniverseHeadExtractor,
)
from sb3_ar4e.recurrent_a2c import RecurrentA2C
from sb3_ar4e.shared_features import AR4EFeaturesExtractor, ar4e_policy_kwargs, share_forward_model
from sb3_ar4e.success_fade import SuccessFade
from sb3_ar4e.threaded_vec_env import ThreadedVecEnv
from sb3_ar4e.timeouts import VecTimeoutAsTerminal
from sb3_ar4e.wrapper import AR4ERewardWrapper

__version__ = "0.1.0"

envs.register_envs()

__all__ = [
    "envs",
    "AR4ECallback",
    "AR4EFeaturesExtractor",
    "AR4EModule",
    "AR4ERewardWrapper",
    "CuriosityModule",
    "ICMModule",
    "LOSS_ROWS",
    "RecurrentA2C",
    "ActionRepresentationModule",
    "StateTransitionNetwork",
    "SuccessFade",
    "UniverseHead",
    "UniverseHeadExtractor",
    "ThreadedVecEnv",
    "VecTimeoutAsTerminal",
    "ar4e_policy_kwargs",
    "share_forward_model",
]
