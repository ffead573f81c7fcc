"""A generated maze of rooms on the ViZDoom engine: a second sparse-reward navigation task beside MyWayHome."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sb3_ar4e.envs.doom_env import DEFAULT_ACTIONS, EPISODE_TIMEOUT_TICS, DoomEnv, check_living_reward
from sb3_ar4e.envs.maze import maze_wad_path
from sb3_ar4e.envs.vizdoom_import import import_vizdoom

GOAL_RADIUS_UNITS = 48.0  # success within this distance of the goal point (the column's own reach is 32)
SUCCESS_REWARD = 1.0
LIVING_REWARD = -0.0001  # per tic, as in MyWayHome's scenario
START_TICS = 10  # tics skipped at the episode start, as in MyWayHome (the pistol is raised by then)


class MazeEnv(DoomEnv):
    """Find the green column in a generated maze of square rooms (see :mod:`sb3_ar4e.envs.maze`).

    The same interface as :class:`~sb3_ar4e.envs.my_way_home.MyWayHomeEnv`: grey ``(1, 42, 42)`` uint8
    frames (``cv2.INTER_AREA``), the actions MOVE_FORWARD, TURN_RIGHT, TURN_LEFT, NOOP held for
    ``frame_skip`` tics, truncation after ``episode_timeout`` tics counted here, and ``info`` with
    ``success``, ``position``, ``angle`` and ``tics``. The player always starts at the centre of the corner
    room ``(0, 0)``, facing the first corridor on the way; the goal is the centre of the room farthest
    from it. An episode terminates with reward ``+1`` (plus the living reward) once the player is within
    ``goal_radius`` of the goal, decided here from POSITION_X/Y; near the goal a step runs one tic at a
    time, so it ends on the tic the goal is reached and the terminal observation is that tic's frame.

    :param size: ``"small"`` (2x2 rooms), ``"medium"`` (3x3) or ``"large"`` (4x4), or ``(rows, cols)``
    :param maze_seed: seed of the maze layout, a non-negative int (``reset(seed=...)`` seeds the engine)
    :param render_mode: ``None`` or ``"rgb_array"`` (colour frame at ``screen_resolution``)
    :param frame_skip: tics each action is repeated for
    :param obs_size: observation side length, or ``(height, width)``
    :param actions: action set, each an available-button name, ``"NOOP"``, or names joined by ``"+"``
    :param screen_resolution: engine screen, a ``vizdoom.ScreenResolution`` name
    :param episode_timeout: tics after which an episode is truncated
    :param goal_radius: success distance from the goal point, map units (over 32, the column's reach)
    :param living_reward: reward per tic, ``0`` for none
    :param cache_dir: where the maze WAD is kept; ``None`` for the default cache
    """

    task_name = "Maze"

    def __init__(
        self,
        size: str | tuple[int, int] = "medium",
        maze_seed: int = 0,
        render_mode: str | None = None,
        frame_skip: int = 4,
        obs_size: int | tuple[int, int] = 42,
        actions: Sequence[str] = DEFAULT_ACTIONS,
        screen_resolution: str = "RES_160X120",
        episode_timeout: int = EPISODE_TIMEOUT_TICS,
        goal_radius: float = GOAL_RADIUS_UNITS,
        living_reward: float = LIVING_REWARD,
        cache_dir: str | Path | None = None,
    ) -> None:
        import_vizdoom()  # a missing vizdoom is reported before a bad argument
        if isinstance(goal_radius, bool) or not isinstance(goal_radius, (int, float)) or not goal_radius > 32:
            # The column stops the player 32 units (its radius plus the player's) from the goal point.
            raise ValueError(f"goal_radius must be a number of map units over 32, got {goal_radius!r}")
        self.goal_radius = float(goal_radius)
        self.living_reward = check_living_reward(living_reward)
        self._wad, self.layout = maze_wad_path(size, maze_seed, cache_dir)
        self.size = (self.layout.rows, self.layout.cols)
        self.maze_seed = self.layout.seed
        self._goal_position = self.layout.goal_position
        super().__init__(
            render_mode=render_mode,
            frame_skip=frame_skip,
            obs_size=obs_size,
            actions=actions,
            screen_resolution=screen_resolution,
            episode_timeout=episode_timeout,
        )

    def __repr__(self) -> str:
        return f"MazeEnv(size={self.size!r}, maze_seed={self.maze_seed!r})"

    @property
    def goal_position(self) -> tuple[float, float]:
        """(x, y) of the goal point, map units."""
        return self._goal_position

    @property
    def start_position(self) -> tuple[float, float]:
        """(x, y) where every episode starts, map units."""
        return self.layout.start_position

    def _scenario_wad(self) -> Path:
        return self._wad

    def _configure_game(self, game: Any, vizdoom: Any) -> None:
        # MyWayHome's config, set here since the maze has no config file.
        game.set_doom_map("MAP01")
        game.set_doom_skill(5)
        game.set_living_reward(self.living_reward)
        game.set_episode_start_time(START_TICS)
        game.set_render_hud(False)
        game.set_mode(vizdoom.Mode.PLAYER)

    def _goal_reached(self) -> bool:
        position = (self._game.get_game_variable(self._variables[0]), self._game.get_game_variable(self._variables[1]))
        return math.dist(position, self._goal_position) <= self.goal_radius

    def _episode_outcome(self) -> tuple[bool, bool, float]:
        # No exit and nothing to die of; is_episode_finished covers an engine-side end all the same.
        success = not self._game.is_episode_finished() and self._goal_reached()
        return success or self._game.is_episode_finished(), success, SUCCESS_REWARD if success else 0.0
