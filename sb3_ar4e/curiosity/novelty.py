"""An episodic factor on intrinsic rewards: 1 / sqrt(visits of a state's coarse code within the episode).

In the manner of RIDE (Raileanu & Rocktaeschel 2020), which divides its reward by the square root of a
state's visit count in the current episode, so that going back and forth where the agent already stands
(turning left and right in place: the failure the AR4E paper names in its section VI) stops paying.
States are counted by a coarse code: a downsampled, quantised frame (Go-Explore's cells), or a SimHash of the
curiosity module's phi (Charikar 2002; Tang et al. 2017).

Measured on sparse MyWayHome (``docs/results/probes/episodic_codes.py``, 300 steps, an untrained AR4E
module), distinct codes for an agent turning in place / a random one / a mostly-forward one: frame 4x4 at 4
levels (the default) 8 / 91 / 67, so a spin revisits its few views; frame 6x6 at 8 levels 95 / 182 / 133, too
fine to tell a spin; phi, 16 bits 2 / 4 / 3: an untrained phi points one way for every frame.

With ``lifelong=True`` the factor also divides by the square root of the code's visits over all episodes and
envs (the count bonus of Tang et al. 2017, the lifelong half of NGU's product): a trained module's error for
a forward move is about the same in the start room as in rooms it has never seen
(``docs/results/probes/novelty_by_region.py``), so only a count tells the places the agent lives in from new
ones. 72-77% of the frame codes met away from the sparse start never occur within 150 units of it.

``"position"`` codes a state by the map cell the env reports (``info["position"]``, floored to
``cell_size``): an oracle place code. It tells whether a factor that pays places rather than views (the
frame code gives a corridor's repeated walls the same few codes, and the start room's varied views many)
gets a curious agent further; it needs an env that reports where the agent is (MyWayHome and the maze do).
"""

from __future__ import annotations

import inspect
from collections import Counter
from typing import Any

import cv2
import numpy as np

from sb3_ar4e.curiosity.lifelong import EpisodicAndLifelong, RandomNetworkDistillation
from sb3_ar4e.curiosity.reachability import EpisodicReachability

#: How a state is coded: ``"frame"`` (a coarse image), ``"phi"`` (SimHash of the module's features) or
#: ``"position"`` (the env's map cell).
NOVELTY_CODES: tuple[str, ...] = ("frame", "phi", "position")
#: Every episodic factor by name: the codes counted by :class:`EpisodicNovelty`, and ``"reachability"``
#: (:class:`~sb3_ar4e.curiosity.reachability.EpisodicReachability`, a learned place memory).
EPISODIC_FACTORS: tuple[str, ...] = (*NOVELTY_CODES, "reachability")
#: What a factor does across episodes: nothing, divide by the code's lifelong count (True), or multiply by NGU's
#: modulator from random network distillation (``"rnd"``, :mod:`~sb3_ar4e.curiosity.lifelong`).
LIFELONG_FACTORS: tuple[bool | str, ...] = (False, True, "rnd")


class EpisodicNovelty:
    """Counts coarse state codes per env within the current episode and gives each transition the factor
    ``1 / sqrt(n)``, n the visits of its next state's code so far (itself included, so a first visit gets 1);
    with ``lifelong``, times ``1 / sqrt(N)``, N the code's visits in every episode of every env so far.

    :param code: ``"frame"``: the frame downsampled to ``frame_size`` (INTER_AREA) and quantised to ``levels``
        grey levels; ``"phi"``: the sign pattern of ``bits`` random projections of phi(s_t+1); ``"position"``:
        the ``cell_size`` x ``cell_size`` cell of ``info["position"]`` after the step
    :param bits: SimHash bits of the ``"phi"`` code (2**bits possible codes)
    :param frame_size: (height, width) of the ``"frame"`` code
    :param levels: grey levels of the ``"frame"`` code
    :param cell_size: side of a ``"position"`` cell in map units (64: about a MyWayHome corridor's width,
        the cell of the coverage measure)
    :param seed: seed of the random projections
    :param lifelong: also divide by the square root of the code's visits over the whole run (kept across
        episodes and resets, saved with :meth:`get_state`; one entry per distinct code)
    """

    def __init__(
        self,
        code: str = "frame",
        bits: int = 16,
        frame_size: tuple[int, int] = (4, 4),
        levels: int = 4,
        cell_size: float = 64.0,
        seed: int = 0,
        lifelong: bool = False,
    ) -> None:
        if code not in NOVELTY_CODES:
            raise ValueError(f"episodic novelty code must be one of {NOVELTY_CODES}, got {code!r}")
        if not 1 <= bits <= 64:
            raise ValueError(f"bits must lie in [1, 64], got {bits}")
        if levels < 2 or 256 % levels:
            raise ValueError(f"levels must divide 256 and be at least 2, got {levels}")
        if not cell_size > 0:
            raise ValueError(f"cell_size must be a positive number of map units, got {cell_size!r}")
        self.cell_size = float(cell_size)
        self.code, self.bits, self.frame_size, self.levels = code, bits, tuple(frame_size), levels
        self.seed, self.lifelong = seed, lifelong
        self._projection: np.ndarray | None = None
        self._counts: list[Counter] = []
        self.lifelong_counts: Counter = Counter()

    @property
    def keeps_run_state(self) -> bool:
        """Whether a checkpoint must save this factor's state: its lifelong counts, with ``lifelong``."""
        return self.lifelong

    def reset(self) -> None:
        """Forget every env's episode counts (the VecEnv was reset); the lifelong counts stay."""
        self._counts = []

    def codes(
        self,
        features: np.ndarray | None,
        frames: np.ndarray,
        channels_first: bool = True,
        positions: np.ndarray | None = None,
        actions: np.ndarray | None = None,
    ) -> list[bytes]:
        """The coarse code of each state.

        :param features: phi of the states, shape (B, d) (needed for the ``"phi"`` code)
        :param frames: the states' frames, (B, C, H, W) or (B, H, W, C), 0-255 (for the ``"frame"`` code)
        :param channels_first: the frames' layout
        :param positions: the states' (x, y) map positions, shape (B, 2) (needed for the ``"position"`` code)
        :param actions: unused (reachability's ``moving_actions`` needs them)
        :return: one hashable code per state
        """
        if self.code == "position":
            if positions is None:
                raise ValueError(
                    "the 'position' episodic code needs each step's info['position'] (x, y), which MyWayHome and "
                    "the maze report; this env's infos have none"
                )
            cells = np.floor(np.asarray(positions, dtype=np.float64) / self.cell_size).astype(np.int64)
            return [row.tobytes() for row in cells]
        if self.code == "phi":
            if features is None:
                raise ValueError("the 'phi' episodic code needs the module's features")
            features = np.asarray(features, dtype=np.float32)
            if self._projection is None or self._projection.shape[0] != features.shape[1]:
                rng = np.random.default_rng(self.seed)
                self._projection = rng.standard_normal((features.shape[1], self.bits)).astype(np.float32)
            signs = features @ self._projection > 0
            return [row.tobytes() for row in np.packbits(signs, axis=1)]
        height, width = self.frame_size
        codes = []
        for frame in np.asarray(frames):
            grey = frame.mean(axis=0 if channels_first else -1) if frame.ndim == 3 else frame
            small = cv2.resize(grey.astype(np.float32), (width, height), interpolation=cv2.INTER_AREA)
            codes.append((small // (256 // self.levels)).astype(np.uint8).tobytes())
        return codes

    def factor(self, codes: list[bytes], done_rows: np.ndarray) -> np.ndarray:
        """Count each env's next-state code and return 1 / sqrt(count) (times 1 / sqrt(lifelong count) with
        ``lifelong``); envs in ``done_rows`` then start a new episode with no counts (their next state was their
        episode's last).

        :param codes: the code of each env's s_t+1, one per env
        :param done_rows: indices of the envs whose episode ended with this step
        :return: float64 factors in (0, 1], shape (n_envs,)
        """
        if len(self._counts) != len(codes):
            self._counts = [Counter() for _ in codes]
        factors = np.empty(len(codes), dtype=np.float64)
        for i, code in enumerate(codes):
            self._counts[i][code] += 1
            visits = self._counts[i][code]
            if self.lifelong:
                self.lifelong_counts[code] += 1
                visits *= self.lifelong_counts[code]
            factors[i] = 1.0 / np.sqrt(visits)
        for i in done_rows:
            self._counts[int(i)].clear()
        return factors

    def distinct_codes(self) -> np.ndarray:
        """Distinct codes each env has visited in its current episode (a diagnostic of how coarse the code is).

        :return: shape (n_envs,)
        """
        return np.array([len(counts) for counts in self._counts], dtype=np.int64)

    def get_state(self) -> dict[str, Any]:
        """:return: the lifelong counts (episode counts belong to episodes a resume does not continue)"""
        return {"lifelong_counts": dict(self.lifelong_counts)}

    def set_state(self, state: dict[str, Any]) -> None:
        """:param state: a dict from :meth:`get_state`"""
        self.lifelong_counts = Counter(state["lifelong_counts"])


def make_episodic_novelty(
    name: str, lifelong: bool | str = False, **kwargs: Any
) -> EpisodicNovelty | EpisodicReachability | EpisodicAndLifelong:
    """The episodic factor of this name.

    :param name: one of :data:`EPISODIC_FACTORS`
    :param lifelong: True: also divide by the lifelong count of the code (for ``"reachability"``, of the
        state's landmark: :class:`~sb3_ar4e.curiosity.landmarks.ReachabilityLandmarks`); ``"rnd"``: also
        multiply by NGU's lifelong modulator (:class:`~sb3_ar4e.curiosity.lifelong.RandomNetworkDistillation`,
        seeded with ``kwargs``' seed), for any factor; False: neither
    :param kwargs: further settings of its class (:class:`EpisodicReachability` for ``"reachability"``, else
        :class:`EpisodicNovelty`), e.g. ``updates=4``
    :raises ValueError: naming the valid factors, or the settings the class takes
    """
    if lifelong not in LIFELONG_FACTORS:
        raise ValueError(f"lifelong must be one of {', '.join(map(repr, LIFELONG_FACTORS))}, got {lifelong!r}")
    if lifelong == "rnd":
        episodic = make_episodic_novelty(name, False, **kwargs)
        return EpisodicAndLifelong(episodic, RandomNetworkDistillation(seed=kwargs.get("seed", 0)))
    if name == "reachability":
        return EpisodicReachability(lifelong=lifelong, **_settings_of(EpisodicReachability, kwargs, ("lifelong",)))
    if name not in NOVELTY_CODES:
        raise ValueError(f"episodic novelty must be one of {EPISODIC_FACTORS}, got {name!r}")
    return EpisodicNovelty(name, lifelong=lifelong, **_settings_of(EpisodicNovelty, kwargs, ("code", "lifelong")))


def _settings_of(factor_class: type, kwargs: dict[str, Any], taken: tuple[str, ...] = ()) -> dict[str, Any]:
    """``kwargs``, refused with the valid names if one is not a setting of ``factor_class``."""
    valid = [name for name in inspect.signature(factor_class).parameters if name not in taken]
    unknown = sorted(set(kwargs) - set(valid))
    if unknown:
        raise ValueError(f"{factor_class.__name__} has no setting {', '.join(unknown)}; valid: {', '.join(valid)}")
    return kwargs
