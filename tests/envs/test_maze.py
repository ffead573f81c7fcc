"""MazeEnv against the real ViZDoom engine: loading, a scripted run to the goal, timeout, VecEnv and Monitor."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from stable_baselines3.common.env_checker import check_env

from sb3_ar4e.envs import MAZE_ENV_IDS, MazeEnv, MazeLayout, make_maze_vec_env

MOVE_FORWARD, TURN_RIGHT, TURN_LEFT, NOOP = range(4)


def _steer_to(target: tuple[float, float], info: dict[str, Any]) -> int:
    """Turn towards the target while more than 10 degrees off (ANGLE grows counter-clockwise), else walk."""
    x, y = info["position"]
    bearing = math.degrees(math.atan2(target[1] - y, target[0] - x))
    error = (bearing - info["angle"] + 180.0) % 360.0 - 180.0
    if abs(error) <= 10.0:
        return MOVE_FORWARD
    return TURN_LEFT if error > 0 else TURN_RIGHT


class _PathFollower:
    """Walks from room centre to room centre along the layout's path (corridors join centres in a line).

    :param layout: the maze
    """

    def __init__(self, layout: MazeLayout) -> None:
        self.waypoints = [layout.room_center(room) for room in layout.path(layout.start_room, layout.goal_room)[1:]]

    def action(self, info: dict[str, Any]) -> int:
        """The next action from the last step's info.

        :param info: the env's info
        """
        while len(self.waypoints) > 1 and math.dist(info["position"], self.waypoints[0]) < 40:
            self.waypoints.pop(0)
        return _steer_to(self.waypoints[0], info)


def test_spaces_and_first_observation(maze_env: MazeEnv) -> None:
    assert maze_env.observation_space.shape == (1, 42, 42)
    assert maze_env.observation_space.dtype == np.uint8
    assert maze_env.action_space.n == 4 and maze_env.noop_action == 3
    assert maze_env.action_names == ("MOVE_FORWARD", "TURN_RIGHT", "TURN_LEFT", "NOOP")
    observation, info = maze_env.reset(seed=0)
    assert observation.shape == (1, 42, 42) and observation.dtype == np.uint8
    assert observation.std() > 10  # walls, floor and ceiling, not a blank frame
    assert info["success"] is False and info["tics"] == 0
    assert info["position"] == pytest.approx(maze_env.start_position)
    assert info["angle"] == pytest.approx(maze_env.layout.start_angle)


@pytest.mark.parametrize("size, maze_seed", [("small", 1), ("large", 3), ((3, 1), 0)])
def test_other_sizes_load_with_real_frames(make_maze_env: Callable, size, maze_seed: int) -> None:
    env = make_maze_env(size, maze_seed=maze_seed)
    observation, info = env.reset(seed=0)
    assert observation.std() > 10
    assert info["position"] == pytest.approx(env.start_position)


def test_scripted_run_reaches_the_goal(make_maze_env: Callable) -> None:
    env = make_maze_env("medium", maze_seed=0, render_mode="rgb_array")
    follower = _PathFollower(env.layout)
    observation, info = env.reset(seed=0)
    rewards, frames, rooms_seen = [], [observation], {env.layout.start_room: observation}
    for _ in range(400):
        observation, reward, terminated, truncated, info = env.step(follower.action(info))
        rewards.append(reward)
        frames.append(observation)
        rooms_seen.setdefault(env.layout.room_at(info["position"]), observation)
        if terminated or truncated:
            break
    assert terminated and not truncated and info["success"] is True
    # +1 plus the living reward of the 1 to 4 tics run before the goal radius was crossed.
    assert 1.0 - 0.0001 * 4 - 1e-9 <= rewards[-1] <= 1.0 - 0.0001 + 1e-9
    assert all(r == pytest.approx(-0.0004) for r in rewards[:-1])
    assert math.dist(info["position"], env.goal_position) <= env.goal_radius
    assert not np.array_equal(frames[-1], frames[-2])  # the terminal frame is the goal tic's, a real one
    rooms_seen.pop(None, None)
    assert set(rooms_seen) == set(env.layout.path(env.layout.start_room, env.layout.goal_room))
    # Rooms look different: no two rooms' first frames are the same picture.
    firsts = list(rooms_seen.values())
    assert all(not np.array_equal(a, b) for i, a in enumerate(firsts) for b in firsts[i + 1 :])
    with pytest.raises(RuntimeError, match="reset"):
        env.step(NOOP)


def test_timeout_truncates_with_a_real_frame(make_maze_env: Callable) -> None:
    env = make_maze_env("small", maze_seed=0, episode_timeout=40, living_reward=0.0)
    env.reset(seed=0)
    for step in range(10):
        observation, reward, terminated, truncated, info = env.step(TURN_LEFT)
        assert (terminated, truncated) == (False, step == 9) and reward == 0.0
    assert info["tics"] == 40 and info["success"] is False
    assert observation.std() > 10


def test_random_agent_does_not_find_the_goal(maze_env: MazeEnv) -> None:
    # Sparse: a seeded random 2100-tic episode on the 3x3 maze does not get there (0 of 200 did when measured).
    maze_env.reset(seed=11)
    maze_env.action_space.seed(11)
    total_reward, steps = 0.0, 0
    while True:
        _, reward, terminated, truncated, info = maze_env.step(maze_env.action_space.sample())
        total_reward += reward
        steps += 1
        if terminated or truncated:
            break
    assert (terminated, truncated, steps, info["success"]) == (False, True, 2100 // 4, False)
    assert total_reward == pytest.approx(-0.0001 * 2100)


def test_vec_env_monitor_records_success(tmp_path) -> None:
    venv = make_maze_vec_env(n_envs=1, seed=0, size="small", maze_seed=2, monitor_dir=str(tmp_path))
    try:
        (layout,) = venv.get_attr("layout")
        follower = _PathFollower(layout)
        venv.reset()
        info = venv.reset_infos[0]
        for _ in range(300):
            _, rewards, dones, infos = venv.step(np.array([follower.action(info)]))
            info = infos[0]
            if dones[0]:
                break
        assert dones[0] and info["episode"]["success"] is True
        assert rewards[0] > 0.99 and info["TimeLimit.truncated"] is False
        assert info["terminal_observation"].shape == (1, 42, 42) and info["terminal_observation"].std() > 10
        assert "success" in (tmp_path / "0.monitor.csv").read_text().splitlines()[1]
        assert venv.get_attr("noop_action") == [3]
    finally:
        venv.close()


def test_vec_env_is_seeded_and_rejects_bad_arguments() -> None:
    venv = make_maze_vec_env(n_envs=2, seed=5, size="small")
    try:
        assert venv.num_envs == 2 and venv.reset().shape == (2, 1, 42, 42)
    finally:
        venv.close()
    with pytest.raises(ValueError, match="unknown maze size"):
        make_maze_vec_env(size="tiny")
    with pytest.raises(ValueError, match="maze_seed"):
        make_maze_vec_env(maze_seed="0")
    with pytest.raises(ValueError, match="not in env_kwargs"):
        make_maze_vec_env(env_kwargs={"size": "small"})
    with pytest.raises(ValueError, match="n_envs"):
        make_maze_vec_env(n_envs=0)


def test_gym_ids_give_the_sizes_and_take_the_maze_seed() -> None:
    assert MAZE_ENV_IDS["medium"] == "sb3_ar4e/Maze-v0" and all(i in gym.registry for i in MAZE_ENV_IDS.values())
    env = gym.make(MAZE_ENV_IDS["small"], maze_seed=3)
    try:
        assert env.unwrapped.size == (2, 2) and env.unwrapped.maze_seed == 3
        assert env.get_wrapper_attr("noop_action") == 3
        _, info = env.reset(seed=0)
        assert info["position"] == pytest.approx(env.unwrapped.start_position)
    finally:
        env.close()


def test_sb3_and_gymnasium_env_checkers_pass(make_maze_env: Callable) -> None:
    env = make_maze_env("small", maze_seed=0)
    check_env(env, warn=True)
    gymnasium_check_env(env, skip_render_check=True)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"size": "huge"}, "expected one of 'small', 'medium', 'large'"),
        ({"maze_seed": 1.5}, "maze_seed must be a non-negative int"),
        ({"maze_seed": "0"}, "maze_seed must be a non-negative int"),
        ({"goal_radius": 20}, "goal_radius"),
        ({"living_reward": "none"}, "living_reward"),
        ({"frame_skip": 0}, "frame_skip"),
        ({"screen_resolution": "RES_1X1"}, "screen_resolution"),
    ],
)
def test_bad_arguments_are_rejected(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        MazeEnv(**kwargs)


def test_close_ends_the_engine_process(child_pids: Callable) -> None:
    before = child_pids()
    env = MazeEnv("small")
    engines = child_pids() - before
    assert len(engines) == 1
    env.close()
    env.close()
    assert not engines & child_pids()
    with pytest.raises(RuntimeError, match=r"MazeEnv\(size=\(2, 2\), maze_seed=0\) is closed"):
        env.reset()
