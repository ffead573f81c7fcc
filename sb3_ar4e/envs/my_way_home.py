"""VizDoom MyWayHome as a gymnasium env, in the dense, sparse and very sparse settings."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sb3_ar4e.envs.doom_env import (
    DEFAULT_ACTIONS,
    DOOM_TICS_PER_SECOND,
    EPISODE_TIMEOUT_TICS,
    NEAR_GOAL_UNITS,
    NOOP,
    DoomEnv,
    check_living_reward,
)
from sb3_ar4e.envs.settings import SPAWN_RANGES, normalize_setting
from sb3_ar4e.envs.vizdoom_import import import_vizdoom
from sb3_ar4e.envs.wad import ARMOUR_POSITION, SHIPPED_CFG_NAME, shipped_wad_path
from sb3_ar4e.envs.wad_cache import patched_wad_path

__all__ = [
    "DEFAULT_ACTIONS",
    "DOOM_TICS_PER_SECOND",
    "EPISODE_TIMEOUT_TICS",
    "NEAR_GOAL_UNITS",
    "NOOP",
    "MyWayHomeEnv",
]


class MyWayHomeEnv(DoomEnv):
    """VizDoom MyWayHome: find the green armour in a maze of nine rooms.

    Observations are grey-scale frames of shape ``(1, height, width)``, uint8, downscaled from the
    engine's screen with ``cv2.INTER_AREA`` (it averages the source pixels under each target pixel,
    so thin walls and edges stay visible instead of aliasing as with nearest or bilinear).
    Each action is held for ``frame_skip`` tics. The reward is the scenario's: +1 at the armour plus
    its living reward of -0.0001 per tic (kept by default as the scenario defines it; the ICM reference's env
    drops it, ``living_reward=0``). An episode
    terminates at the armour (``info["success"]`` True) and is truncated after
    ``episode_timeout`` tics; the timeout is counted here instead of by the engine so that the last
    observation of a truncated episode is a real frame, which SB3 bootstraps from.
    On termination the engine has no frame left, so near the armour a step runs one tic at a time and the
    last observation is the frame of the last tic before the pickup: the action's effect shows in it, unless
    the pickup came on the step's first tic (then the previous frame is all there is).

    ``info`` on every step and on reset: ``success`` (bool), ``position`` (x, y map units, from
    POSITION_X/Y), ``angle`` (degrees, from ANGLE) and ``tics`` (tics since the episode started).

    :param setting: ``"dense"`` (spawn on one of 17 map spots), ``"sparse"`` (map spot 10) or
        ``"very_sparse"`` (map spot 15)
    :param render_mode: ``None`` or ``"rgb_array"`` (colour frame at ``screen_resolution``)
    :param frame_skip: tics each action is repeated for
    :param obs_size: observation side length, or ``(height, width)``
    :param actions: action set, each an available-button name, ``"NOOP"``, or names joined by ``"+"``
        for buttons pressed together
    :param screen_resolution: engine screen, a ``vizdoom.ScreenResolution`` name
    :param episode_timeout: tics after which an episode is truncated
    :param wad_path: WAD to load instead of the setting's (e.g. from ``patched_wad_path``)
    :param living_reward: reward per tic instead of the scenario's -0.0001; None (default) keeps the scenario's
    """

    task_name = "MyWayHome"
    _goal_position = ARMOUR_POSITION

    def __init__(
        self,
        setting: str = "dense",
        render_mode: str | None = None,
        frame_skip: int = 4,
        obs_size: int | tuple[int, int] = 42,
        actions: Sequence[str] = DEFAULT_ACTIONS,
        screen_resolution: str = "RES_160X120",
        episode_timeout: int = EPISODE_TIMEOUT_TICS,
        wad_path: str | Path | None = None,
        living_reward: float | None = None,
    ) -> None:
        import_vizdoom()  # a missing vizdoom is reported before a bad setting
        self.setting = normalize_setting(setting)
        self.living_reward = None if living_reward is None else check_living_reward(living_reward)
        self._wad_override = Path(wad_path) if wad_path is not None else None
        super().__init__(
            render_mode=render_mode,
            frame_skip=frame_skip,
            obs_size=obs_size,
            actions=actions,
            screen_resolution=screen_resolution,
            episode_timeout=episode_timeout,
        )

    def __repr__(self) -> str:
        return f"MyWayHomeEnv(setting={self.setting!r}, wad={self.wad_path.name!r})"

    def _scenario_wad(self) -> Path:
        if self._wad_override is not None:
            return self._wad_override
        if self.setting == "dense":
            return shipped_wad_path()
        return patched_wad_path(*SPAWN_RANGES[self.setting])

    def _configure_game(self, game: Any, vizdoom: Any) -> None:
        # The shipped config: skill 5, living reward -0.0001, 10 start tics, no HUD.
        game.load_config(str(Path(vizdoom.scenarios_path) / SHIPPED_CFG_NAME))
        if self.living_reward is not None:
            game.set_living_reward(self.living_reward)

    def _episode_outcome(self) -> tuple[bool, bool, float]:
        # The engine timeout is off, so a finished episode means the map exit at the armour.
        terminated = self._game.is_episode_finished()
        return terminated, terminated and not self._game.is_player_dead(), 0.0
