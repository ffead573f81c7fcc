"""Intrinsic rewards of a VecEnv's consecutive steps, encoding each frame once."""

from __future__ import annotations

import numpy as np
import torch as th

from sb3_ar4e.curiosity.base import CuriosityModule
from sb3_ar4e.curiosity.encoding import Encoding
from sb3_ar4e.curiosity.lifelong import EpisodicAndLifelong
from sb3_ar4e.curiosity.novelty import EpisodicNovelty
from sb3_ar4e.curiosity.reachability import EpisodicReachability


class IntrinsicRewardStream:
    """Gives the same rewards as ``module.intrinsic_reward`` step after step, but keeps the encoding of
    s_t+1 computed for this step's reward as the encoding of the next step's s_t. Only where an episode
    ended (s_t+1 is the terminal frame, the next s_t a reset frame) or after the module's weights changed
    is a frame encoded again.

    Each step's errors get the episodic factor when there is one, then the module's :meth:`reward_from_error`
    (which sees the step's episode ends, so ``"return"`` normalisation tracks each env).

    :param module: the curiosity module: its reward normalisation and eta turn errors into rewards
    :param novelty: an episodic factor on the rewards, or None
    :param novelty_after_normalization: apply the factor after the module's reward normalisation rather than
        before it (see :meth:`CuriosityModule.reward_from_error`)
    """

    def __init__(
        self,
        module: CuriosityModule,
        novelty: EpisodicNovelty | EpisodicReachability | EpisodicAndLifelong | None = None,
        novelty_after_normalization: bool = False,
    ) -> None:
        self.module = module
        self.novelty = novelty
        self.novelty_after_normalization = novelty_after_normalization
        self._encoded: Encoding | None = None
        self._version = -1

    def reset(self) -> None:
        """Forget the cached encoding, the episodic counts and the running returns (the VecEnv was reset)."""
        self._encoded = None
        if self.novelty is not None:
            self.novelty.reset()
        if self.module.reward_normalizer is not None:
            self.module.reward_normalizer.reset()

    def step(
        self,
        observations: np.ndarray,
        actions: np.ndarray,
        next_observations: np.ndarray,
        new_observations: np.ndarray,
        done_rows: np.ndarray,
        positions: np.ndarray | None = None,
    ) -> np.ndarray:
        """Rewards of one VecEnv step.

        :param observations: s_t of every env
        :param actions: a_t
        :param next_observations: s_t+1 (terminal frames where an episode ended)
        :param new_observations: what the VecEnv returned, the next step's s_t
        :param done_rows: indices of the envs whose episode ended
        :param positions: each env's (x, y) after the step, for a ``"position"`` episodic code
        :return: float32 rewards, shape (n_envs,)
        """
        module = self.module
        with th.inference_mode():
            if self._encoded is None or self._version != module.weights_version:
                self._encoded = module.encode_observations(observations)
            next_images = module.layout.to_tensor(next_observations, module.device)
            error, next_encoded = module.error_and_next_encoding(
                self._encoded, module.action_tensor(actions), next_images
            )
            factor = None
            if self.novelty is not None:
                features = module.features(next_encoded).float().cpu().numpy() if self.novelty.code == "phi" else None
                channels_first = module.layout.channels_first
                codes = self.novelty.codes(features, next_observations, channels_first, positions, actions)
                factor = self.novelty.factor(codes, done_rows)
            if len(done_rows):
                rows = th.as_tensor(done_rows, device=module.device)
                reset_encoded = module.encode_observations(new_observations[done_rows])
                next_encoded = tuple(t.index_copy(0, rows, r) for t, r in zip(next_encoded, reset_encoded, strict=True))
        self._encoded, self._version = next_encoded, module.weights_version
        dones = np.zeros(len(error), dtype=bool)
        dones[done_rows] = True
        return self.module.reward_from_error(error, factor, dones, actions, self.novelty_after_normalization)
