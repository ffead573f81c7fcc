"""sb3-ar4e: AR4E curiosity (Oh & Cavallaro) and the ICM baseline for Stable-Baselines3."""

from sb3_ar4e.networks import (
    ActionRepresentationModule,
    StateTransitionNetwork,
    UniverseHead,
    UniverseHeadExtractor,
)

__version__ = "0.1.0"

__all__ = [
    "ActionRepresentationModule",
    "StateTransitionNetwork",
    "UniverseHead",
    "UniverseHeadExtractor",
]
