"""A lifelong factor on r_i: random network distillation (Burda et al., 2019) as the modulator of Never Give Up
(Badia et al., 2020), ``alpha = clip(1 + (e - mean(e)) / std(e), 1, max_modulator)``, e the error of a predictor
trained to match a fixed random network on the frames the run has met.

An episodic factor forgets at every episode's end. An agent whose episodes all start in one place is then paid
anew each episode for the same nearby rooms, and nothing tells it which rooms the whole run has hardly seen.
A frame the predictor has trained on often gets ``alpha`` 1; a frame of a place the run has rarely or never
been gets up to ``max_modulator``. :class:`EpisodicAndLifelong` multiplies an episodic factor by it, as NGU does.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch as th
from torch import nn

from sb3_ar4e.curiosity.diagnostics import MeansSincePop
from sb3_ar4e.curiosity.normalization import window_weight
from sb3_ar4e.networks import UniverseHead, to_channels_last


class RandomNetworkDistillation:
    """A fixed random network of frames and a predictor that learns it, online, on the frames the run meets;
    :meth:`modulator` gives each frame NGU's ``alpha`` from the predictor's error.

    The target is the universe head and a linear layer to ``feature_dim``; the predictor the universe head and
    two linear layers (RND's predictor is the larger, so it can fit the target). Both see the frames whitened per
    pixel by the running mean and std of the frames met, clipped to [-5, 5] (RND's observation normalisation,
    without which a random network's outputs barely differ between frames). The predictor trains every
    ``train_interval`` calls on the frames of those calls, so each frame is learned once as the run meets it.

    :param max_modulator: the cap L of ``alpha`` (5, NGU's)
    :param feature_dim: outputs of the target network
    :param train_interval: :meth:`modulator` calls (VecEnv steps) between predictor updates (20: one A3C rollout)
    :param updates: Adam steps per interval, each on all the frames of the interval
    :param learning_rate: the predictor's Adam learning rate (1e-4, RND's)
    :param window: errors (and frames) the running means and stds of e (and of each pixel) mostly reflect
    :param seed: seed of both networks' weights
    """

    def __init__(
        self,
        max_modulator: float = 5.0,
        feature_dim: int = 128,
        train_interval: int = 20,
        updates: int = 1,
        learning_rate: float = 1e-4,
        window: int = 10_000,
        seed: int = 0,
    ) -> None:
        if not max_modulator >= 1.0:
            raise ValueError(f"max_modulator must be at least 1 (alpha lies in [1, L]), got {max_modulator}")
        if feature_dim < 1 or train_interval < 1 or updates < 0 or window < 1:
            raise ValueError(
                f"feature_dim, train_interval and window >= 1 and updates >= 0 expected, got {feature_dim}, "
                f"{train_interval}, {window}, {updates}"
            )
        self.max_modulator, self.feature_dim = float(max_modulator), feature_dim
        self.train_interval, self.updates, self.learning_rate = train_interval, updates, learning_rate
        self.window, self.seed = window, seed
        self.target: nn.Module | None = None
        self.predictor: nn.Module | None = None
        self.optimizer: th.optim.Adam | None = None
        self.n_updates = 0
        self.error_mean, self.error_var, self.error_count = 0.0, 0.0, 0
        self.pixel_mean: np.ndarray | None = None  # (C, H, W), of frames in [0, 1]
        self.pixel_var: np.ndarray | None = None
        self.pixel_count = 0
        self._pending: list[np.ndarray] = []
        self._statistics = MeansSincePop()

    def _build(self, frame_shape: tuple[int, ...]) -> None:
        channels, height, width = frame_shape
        # built outside the reward stream's inference mode, whose tensors autograd cannot train
        with th.inference_mode(False), th.random.fork_rng():
            th.manual_seed(self.seed)
            head = UniverseHead(channels, height, width)
            target = nn.Sequential(head, nn.Linear(head.output_dim, self.feature_dim)).requires_grad_(False)
            head = UniverseHead(channels, height, width)
            predictor = nn.Sequential(
                head, nn.Linear(head.output_dim, 256), nn.ReLU(), nn.Linear(256, self.feature_dim)
            )
            self.target, self.predictor = to_channels_last(target), to_channels_last(predictor)
        self.optimizer = th.optim.Adam(self.predictor.parameters(), lr=self.learning_rate)
        self.frame_shape = tuple(frame_shape)

    def errors(self, frames: np.ndarray) -> th.Tensor:
        """The predictor's mean squared error at the target's output, per frame.

        :param frames: uint8 (B, C, H, W)
        :return: shape (B,)
        """
        images = self.whiten(frames)
        return (self.predictor(images) - self.target(images)).pow(2).mean(dim=1)

    def whiten(self, frames: np.ndarray) -> th.Tensor:
        """Frames in [0, 1], less the running mean of each pixel, over its running std, clipped to [-5, 5].

        :param frames: uint8 (B, C, H, W)
        :return: float32, the same shape
        """
        images = np.asarray(frames, dtype=np.float64) / 255.0
        if self.pixel_mean is not None:
            images = np.clip((images - self.pixel_mean) / (np.sqrt(self.pixel_var) + 1e-2), -5.0, 5.0)
        return th.as_tensor(images, dtype=th.float32)

    def modulator(self, frames: np.ndarray) -> np.ndarray:
        """NGU's ``alpha`` of each frame, after folding the frames' errors into the running mean and std; the
        frames are kept for the next update, which comes every ``train_interval`` calls.

        :param frames: s_t+1 of every env, uint8 (B, C, H, W)
        :return: float64 in [1, max_modulator], shape (B,)
        """
        frames = np.asarray(frames)
        if self.predictor is None:
            self._build(frames.shape[1:])
        elif frames.shape[1:] != self.frame_shape:
            raise ValueError(f"the lifelong novelty was built for frames {self.frame_shape}, got {frames.shape[1:]}")
        self._update_pixel_statistics(frames)
        with th.no_grad():
            errors = self.errors(frames).double().numpy()
        self._update_error_statistics(errors)
        std = np.sqrt(self.error_var) + 1e-12
        alpha = np.clip(1.0 + (errors - self.error_mean) / std, 1.0, self.max_modulator)
        self._statistics.add("error", float(errors.mean()))
        self._statistics.add("modulator_mean", float(alpha.mean()))
        self._pending.append(frames.copy())
        if len(self._pending) >= self.train_interval:
            self._train(np.concatenate(self._pending))
            self._pending = []
        return alpha

    def _update_error_statistics(self, errors: np.ndarray) -> None:
        self.error_mean, self.error_var, self.error_count = _running_moments(
            errors, self.error_mean, self.error_var, self.error_count, self.window
        )

    def _update_pixel_statistics(self, frames: np.ndarray) -> None:
        images = frames.astype(np.float64) / 255.0
        mean = self.pixel_mean if self.pixel_mean is not None else np.zeros(images.shape[1:])
        var = self.pixel_var if self.pixel_var is not None else np.zeros(images.shape[1:])
        self.pixel_mean, self.pixel_var, self.pixel_count = _running_moments(
            images, mean, var, self.pixel_count, self.window
        )

    def _train(self, frames: np.ndarray) -> None:
        with th.inference_mode(False), th.enable_grad():  # the reward stream runs in inference mode
            for _ in range(self.updates):
                loss = self.errors(frames).mean()
                self.optimizer.zero_grad()
                loss.backward()
                self.optimizer.step()
                self.n_updates += 1
                self._statistics.add("loss", float(loss.detach()))

    def pop_statistics(self) -> dict[str, float]:
        """Means since the last call: the predictor's ``error`` and training ``loss``, and ``modulator_mean``."""
        return self._statistics.pop()

    def get_state(self) -> dict[str, Any]:
        """:return: both networks' weights, Adam's state, the update count and the error statistics (the
        frames of an unfinished interval are not kept)"""
        if self.predictor is None:
            return {}
        return copy.deepcopy(  # a copy: Adam's live moments would otherwise be shared with whoever loads it
            {
                "frame_shape": self.frame_shape,
                "target": self.target.state_dict(),
                "predictor": self.predictor.state_dict(),
                "optimizer": self.optimizer.state_dict(),
                "n_updates": self.n_updates,
                "error_statistics": (self.error_mean, self.error_var, self.error_count),
                "pixel_statistics": (self.pixel_mean, self.pixel_var, self.pixel_count),
            }
        )

    def set_state(self, state: dict[str, Any]) -> None:
        """:param state: a dict from :meth:`get_state`"""
        if not state:
            return
        self._build(tuple(state["frame_shape"]))
        self.target.load_state_dict(state["target"])
        self.predictor.load_state_dict(state["predictor"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.n_updates = int(state["n_updates"])
        self.error_mean, self.error_var, self.error_count = state["error_statistics"]
        self.pixel_mean, self.pixel_var, self.pixel_count = copy.deepcopy(state["pixel_statistics"])
        self._pending = []


class EpisodicAndLifelong:
    """An episodic factor times a lifelong one, NGU's product: ``factor = episodic * alpha(s_t+1)``. It is used
    as the episodic factor is (:meth:`codes`, then :meth:`factor`, each VecEnv step), and a checkpoint saves
    both parts.

    :param episodic: an :class:`~sb3_ar4e.curiosity.EpisodicNovelty` or
        :class:`~sb3_ar4e.curiosity.reachability.EpisodicReachability`
    :param lifelong: the lifelong factor; default a :class:`RandomNetworkDistillation` with its defaults
    """

    #: the predictor and its statistics are part of a run's state
    keeps_run_state = True

    def __init__(self, episodic: Any, lifelong: RandomNetworkDistillation | None = None) -> None:
        self.episodic = episodic
        self.lifelong = lifelong if lifelong is not None else RandomNetworkDistillation()
        self._alpha: np.ndarray | None = None

    @property
    def code(self) -> str:
        """The episodic factor's code (the wrapper reads it to pass positions or phi)."""
        return self.episodic.code

    def reset(self) -> None:
        """Reset the episodic factor (the VecEnv was reset); the lifelong one keeps what it learned."""
        self.episodic.reset()

    def codes(
        self,
        features: np.ndarray | None,
        frames: np.ndarray,
        channels_first: bool = True,
        positions: np.ndarray | None = None,
        actions: np.ndarray | None = None,
    ) -> Any:
        """The episodic factor's codes of s_t+1; the lifelong factor's ``alpha`` of the same frames is kept for
        :meth:`factor`.

        :param features: phi(s_t+1), for the ``"phi"`` code
        :param frames: s_t+1 of every env, (B, C, H, W) or (B, H, W, C), uint8
        :param channels_first: the frames' layout
        :param positions: each env's position, for the ``"position"`` code
        :param actions: a_t of every env, for reachability's ``moving_actions``
        """
        frames = np.asarray(frames)
        if frames.ndim != 4:
            raise ValueError(
                f"the lifelong novelty needs image batches (B, C, H, W) or (B, H, W, C), got {frames.shape}"
            )
        self._alpha = self.lifelong.modulator(frames if channels_first else frames.transpose(0, 3, 1, 2))
        return self.episodic.codes(features, frames, channels_first, positions, actions)

    def factor(self, codes: Any, done_rows: np.ndarray) -> np.ndarray:
        """The episodic factor of the step times ``alpha``.

        :param codes: :meth:`codes` of each env's s_t+1
        :param done_rows: indices of the envs whose episode ended with this step
        :return: float64, shape (n_envs,)
        """
        assert self._alpha is not None, "call codes() first"
        factor, self._alpha = self.episodic.factor(codes, done_rows) * self._alpha, None
        return factor

    def get_state(self) -> dict[str, Any]:
        """:return: both factors' states"""
        episodic = self.episodic.get_state() if self.episodic.keeps_run_state else {}
        return {"episodic": episodic, "lifelong": self.lifelong.get_state()}

    def set_state(self, state: dict[str, Any]) -> None:
        """:param state: a dict from :meth:`get_state`"""
        if state.get("episodic"):
            self.episodic.set_state(state["episodic"])
        self.lifelong.set_state(state.get("lifelong", {}))


def _running_moments(samples: np.ndarray, mean: Any, var: Any, count: int, window: int) -> tuple[Any, Any, int]:
    """Mean and variance over the first axis of ``samples`` folded into running ones, weighted as
    :func:`~sb3_ar4e.curiosity.normalization.window_weight` weighs a batch: the batch's own spread plus its
    mean's shift from the running mean."""
    weight = window_weight(len(samples), count, window)
    delta = samples.mean(axis=0) - mean
    var = (1 - weight) * (var + weight * delta**2) + weight * samples.var(axis=0)
    return mean + weight * delta, var, count + len(samples)
