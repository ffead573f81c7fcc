"""Base of this project's ViZDoom gymnasium envs: frames, actions, timeout and engine handling they share."""

from __future__ import annotations

import contextlib
import math
import os
import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, TypeVar

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_ar4e.envs.vizdoom_import import import_vizdoom
from sb3_ar4e.envs.wad_cache import default_cache_dir

# The paper's one-hot order; "NOOP" presses nothing.
DEFAULT_ACTIONS: tuple[str, ...] = ("MOVE_FORWARD", "TURN_RIGHT", "TURN_LEFT", "NOOP")
NOOP = "NOOP"
EPISODE_TIMEOUT_TICS = 2100  # the scenario's episode_timeout, in tics after the 10 start tics
# Within this many map units of the goal a step runs tic by tic, so the frame at the goal is at hand:
# 4 tics at the player's top speed (about 17 units a tic) plus the pickup reach (player 16 + item 20 radius).
NEAR_GOAL_UNITS = 128.0
DOOM_TICS_PER_SECOND = 35

_ENGINE_ERROR_NAMES = (
    "ViZDoomUnexpectedExitException",
    "ViZDoomIsNotRunningException",
    "ViZDoomErrorException",
    "SignalException",  # older vizdoom releases raise it when the engine gets a signal
    "SharedMemoryException",
    "MessageQueueException",
)

_Result = TypeVar("_Result")


class EngineError(RuntimeError):
    """A ViZDoom engine process of an env died or failed; the message names the env."""


_CHDIR_LOCK = threading.Lock()  # the working directory is the process's: one engine start at a time


def engine_home() -> Path:
    """Where the engines keep their ``_vizdoom.ini`` and ``_vizdoom/`` folder: ``vizdoom/`` in the cache
    directory (:func:`~sb3_ar4e.envs.wad_cache.default_cache_dir`), not the user's working directory."""
    home = (default_cache_dir() / "vizdoom").resolve()
    home.mkdir(parents=True, exist_ok=True)
    return home


@contextlib.contextmanager
def _working_directory(path: Path) -> Iterator[None]:
    """Start an engine process in ``path`` (it inherits the working directory), then come back."""
    with _CHDIR_LOCK:
        previous = os.getcwd()
        os.chdir(path)
        try:
            yield
        finally:
            os.chdir(previous)


class DoomEnv(gym.Env[np.ndarray, np.int64]):
    """A ViZDoom map as a gymnasium env: grey ``(1, height, width)`` uint8 frames, discrete actions held for
    ``frame_skip`` tics, truncation after ``episode_timeout`` tics counted here (so the last frame is real).

    Subclasses give the WAD (:meth:`_scenario_wad`), the engine settings (:meth:`_configure_game`), the goal
    point ``_goal_position`` and the episode outcome (:meth:`_episode_outcome`). Within ``NEAR_GOAL_UNITS``
    of the goal a step runs one tic at a time, reading each tic's frame and stopping at the goal.

    ``info`` on every step and on reset: ``success`` (bool), ``position`` (x, y map units, from
    POSITION_X/Y), ``angle`` (degrees, from ANGLE) and ``tics`` (tics since the episode started); on an
    episode's last step also ``is_success``, the name SB3's EvalCallback and rl-zoo3 read.

    :param render_mode: ``None`` or ``"rgb_array"`` (colour frame at ``screen_resolution``)
    :param frame_skip: tics each action is repeated for
    :param obs_size: observation side length, or ``(height, width)``
    :param actions: action set, each an available-button name, ``"NOOP"``, or names joined by ``"+"``
        for buttons pressed together
    :param screen_resolution: engine screen, a ``vizdoom.ScreenResolution`` name
    :param episode_timeout: tics after which an episode is truncated
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": DOOM_TICS_PER_SECOND / 4}
    #: Names the task in error messages.
    task_name = "Doom"
    _goal_position: tuple[float, float] = (math.inf, math.inf)

    def __init__(
        self,
        render_mode: str | None = None,
        frame_skip: int = 4,
        obs_size: int | tuple[int, int] = 42,
        actions: Sequence[str] = DEFAULT_ACTIONS,
        screen_resolution: str = "RES_160X120",
        episode_timeout: int = EPISODE_TIMEOUT_TICS,
    ) -> None:
        vizdoom = import_vizdoom()
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if not isinstance(frame_skip, (int, np.integer)) or frame_skip < 1:
            raise ValueError(f"frame_skip must be a positive int, got {frame_skip!r}")
        if not isinstance(episode_timeout, (int, np.integer)) or episode_timeout < 1:
            raise ValueError(f"episode_timeout must be a positive number of tics, got {episode_timeout!r}")
        self.render_mode = render_mode
        self.frame_skip = int(frame_skip)
        self.episode_timeout = int(episode_timeout)
        self.obs_height, self.obs_width = _parse_obs_size(obs_size)
        self.action_names = tuple(actions)
        buttons, self._button_states = _parse_actions(self.action_names, vizdoom.Button)
        # The curiosity wrapper reads this through VecEnv.get_attr; None if no action is a no-op.
        self.noop_action: int | None = next(
            (index for index, state in enumerate(self._button_states) if not any(state)), None
        )
        self.metadata = {**self.metadata, "render_fps": DOOM_TICS_PER_SECOND / self.frame_skip}
        self.observation_space = spaces.Box(0, 255, (1, self.obs_height, self.obs_width), np.uint8)
        self.action_space = spaces.Discrete(len(self._button_states))

        self.wad_path = self._scenario_wad()
        if not self.wad_path.is_file():
            raise FileNotFoundError(f"{self.task_name} WAD not found: {self.wad_path}")
        if not hasattr(vizdoom.ScreenResolution, str(screen_resolution)):
            raise ValueError(f"unknown screen_resolution {screen_resolution!r}; expected e.g. 'RES_160X120'")

        self._engine_errors = tuple(
            error for name in _ENGINE_ERROR_NAMES if isinstance(error := getattr(vizdoom, name, None), type)
        )
        self._game = vizdoom.DoomGame()
        self._configure_game(self._game, vizdoom)
        self._game.set_doom_scenario_path(str(Path(self.wad_path).resolve()))  # the engine starts elsewhere
        self._game.set_window_visible(False)
        self._game.set_sound_enabled(False)
        self._game.set_screen_resolution(getattr(vizdoom.ScreenResolution, str(screen_resolution)))
        # Colour even when not rendering, so observations do not depend on render_mode.
        self._game.set_screen_format(vizdoom.ScreenFormat.RGB24)
        self._game.set_available_buttons(buttons)
        self._variables = (
            vizdoom.GameVariable.POSITION_X,
            vizdoom.GameVariable.POSITION_Y,
            vizdoom.GameVariable.ANGLE,
        )
        self._game.set_available_game_variables(list(self._variables))
        self._game.set_episode_timeout(0)  # truncation is counted in step(), see the class docstring
        home = engine_home()
        self._game.set_doom_config_path(str(home / "_vizdoom.ini"))
        with _working_directory(home):  # the engine writes its _vizdoom/ folder where it starts
            self._engine_call(self._game.init)
        self._closed = False
        self._needs_reset = True
        self._frame_rgb: np.ndarray | None = None
        self._observation = np.zeros(self.observation_space.shape, dtype=np.uint8)
        self._position = (math.inf, math.inf)

    def _scenario_wad(self) -> Path:
        """The WAD to load; called once the common arguments are checked."""
        raise NotImplementedError

    def _configure_game(self, game: Any, vizdoom: Any) -> None:
        """Engine settings of the task (config file, map, skill, living reward), before the common ones."""
        raise NotImplementedError

    def _goal_reached(self) -> bool:
        """Whether the player stands at the goal after the last tic (checked tic by tic near the goal)."""
        return False

    def _episode_outcome(self) -> tuple[bool, bool, float]:
        """``(terminated, success, reward on top of the engine's)`` after a step's tics."""
        raise NotImplementedError

    def _engine_call(self, function: Callable[..., _Result], *args: Any) -> _Result:
        """Call into the engine, turning a dead engine process into an :class:`EngineError` naming the env."""
        try:
            return function(*args)
        except self._engine_errors as error:
            self._needs_reset = True
            raise EngineError(
                f"{self!r}: the ViZDoom engine process failed or exited ({type(error).__name__}: {error}); "
                "close this env and make a new one"
            ) from error

    def _read_frame(self) -> None:
        state = self._game.get_state()
        if state is None:  # episode over: keep the previous frame
            return
        self._frame_rgb = state.screen_buffer
        grey = cv2.cvtColor(self._frame_rgb, cv2.COLOR_RGB2GRAY)
        if grey.shape != (self.obs_height, self.obs_width):
            grey = cv2.resize(grey, (self.obs_width, self.obs_height), interpolation=cv2.INTER_AREA)
        self._observation = grey[np.newaxis]

    def _info(self, success: bool) -> dict[str, Any]:
        x, y, angle = (self._game.get_game_variable(variable) for variable in self._variables)
        self._position = (x, y)
        tics = self._game.get_episode_time() - self._game.get_episode_start_time()
        return {"success": success, "position": (float(x), float(y)), "angle": float(angle), "tics": int(tics)}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; whatever the map randomises (spawn spot, facing angle) comes from the engine's seed.

        :param seed: seeds this env's generator, which draws the engine seed of every episode
        :param options: unused
        """
        if self._closed:
            raise RuntimeError(f"{self!r} is closed")
        super().reset(seed=seed)
        self._engine_call(self._game.set_seed, int(self.np_random.integers(2**31 - 1)))
        self._engine_call(self._game.new_episode)
        self._needs_reset = False
        self._engine_call(self._read_frame)
        return self._observation.copy(), self._engine_call(self._info, False)

    def step(self, action: int | np.integer) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold ``action`` for ``frame_skip`` tics.

        :param action: index into the action set
        """
        if self._needs_reset:
            raise RuntimeError(f"{self!r}: call reset() before step() (after creation or an episode end)")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an int in [0, {self.action_space.n}), got {action!r}")
        reward = self._engine_call(self._act, self._button_states[int(action)])
        terminated, success, bonus = self._engine_call(self._episode_outcome)
        self._engine_call(self._read_frame)
        info = self._engine_call(self._info, success)
        truncated = not terminated and info["tics"] >= self.episode_timeout
        self._needs_reset = terminated or truncated
        if self._needs_reset:  # the key SB3's EvalCallback and rl-zoo3 read for a success rate
            info["is_success"] = success
        return self._observation.copy(), float(reward + bonus), terminated, truncated, info

    def _act(self, buttons: list[int]) -> float:
        """Hold the buttons for ``frame_skip`` tics; near the goal tic by tic, reading each tic's frame."""
        if math.dist(self._position, self._goal_position) > NEAR_GOAL_UNITS:
            return self._game.make_action(buttons, self.frame_skip)
        reward = 0.0
        for _ in range(self.frame_skip):
            reward += self._game.make_action(buttons, 1)
            if self._game.is_episode_finished():
                break
            self._read_frame()
            if self._goal_reached():
                break
        return reward

    def render(self) -> np.ndarray | None:
        """The last colour frame, ``(height, width, 3)`` uint8, if ``render_mode="rgb_array"``."""
        if self.render_mode != "rgb_array":
            return None
        if self._frame_rgb is None:
            raise RuntimeError(f"{self!r}: call reset() before render()")
        return self._frame_rgb.copy()

    def close(self) -> None:
        """End the engine process; safe to call more than once."""
        if not getattr(self, "_closed", True):
            self._closed = True
            self._game.close()


def check_living_reward(living_reward: Any) -> float:
    """:return: ``living_reward`` as a float

    :param living_reward: reward per tic
    :raises ValueError: for a non-number (a bool included)
    """
    if isinstance(living_reward, bool) or not isinstance(living_reward, (int, float)):
        raise ValueError(f"living_reward must be a number (reward per tic), got {living_reward!r}")
    return float(living_reward)


def _parse_obs_size(obs_size: int | tuple[int, int]) -> tuple[int, int]:
    size = (obs_size, obs_size) if isinstance(obs_size, (int, np.integer)) else tuple(obs_size)
    if len(size) != 2 or not all(isinstance(s, (int, np.integer)) and s > 0 for s in size):
        raise ValueError(f"obs_size must be a positive int or (height, width), got {obs_size!r}")
    return int(size[0]), int(size[1])


def _parse_actions(actions: Sequence[str], button_enum: Any) -> tuple[list[Any], list[list[int]]]:
    """Buttons to make available and the button state of each action."""
    if isinstance(actions, str) or len(actions) == 0:
        raise ValueError(f"actions must be a non-empty sequence of names, got {actions!r}")
    pressed_per_action = []
    for action in actions:
        names = [] if action == NOOP else [name.strip() for name in str(action).split("+")]
        unknown = [name for name in names if not hasattr(button_enum, name)]
        if unknown:
            raise ValueError(f"unknown button(s) {unknown} in action {action!r}; use vizdoom.Button names or 'NOOP'")
        pressed_per_action.append(names)
    buttons = list(dict.fromkeys(name for names in pressed_per_action for name in names))
    states = [[int(button in names) for button in buttons] for names in pressed_per_action]
    return [getattr(button_enum, name) for name in buttons], states
