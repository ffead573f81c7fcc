"""MyWayHomeEnv against the real ViZDoom engine."""

from __future__ import annotations

import math
import os
import signal
import sys
import time
from collections.abc import Callable

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from stable_baselines3.common.env_checker import check_env

from sb3_ar4e.envs import (
    ARMOUR_POSITION,
    SPARSE_SPAWN_POSITION,
    VERY_SPARSE_SPAWN_POSITION,
    MyWayHomeEnv,
    patched_wad_path,
    read_map_geometry,
)
from sb3_ar4e.envs.doom_env import engine_home
from sb3_ar4e.envs.vizdoom_import import import_vizdoom

MOVE_FORWARD, TURN_RIGHT, TURN_LEFT, NOOP = range(4)
SPAWN_TOLERANCE = 2.0  # map units; the script teleports exactly onto the spot


def test_spaces_and_first_observation(dense_env: MyWayHomeEnv) -> None:
    assert dense_env.observation_space.shape == (1, 42, 42)
    assert dense_env.observation_space.dtype == np.uint8
    assert dense_env.action_space.n == 4
    assert dense_env.noop_action == 3
    observation, info = dense_env.reset(seed=0)
    assert observation.shape == (1, 42, 42) and observation.dtype == np.uint8
    assert dense_env.observation_space.contains(observation)
    assert observation.std() > 0  # a real frame, not a blank
    assert info["success"] is False
    assert len(info["position"]) == 2 and info["tics"] == 0


def test_dense_spawns_on_several_map_spots(dense_env: MyWayHomeEnv) -> None:
    spots = read_map_geometry().spawn_spots
    spawned_on = set()
    for seed in range(12):
        _, info = dense_env.reset(seed=seed)
        tid, distance = min(((tid, math.dist(info["position"], xy)) for tid, xy in spots.items()), key=lambda t: t[1])
        assert distance < SPAWN_TOLERANCE, f"seed {seed} spawned at {info['position']}, on no map spot"
        spawned_on.add(tid)
    assert len(spawned_on) >= 4


@pytest.mark.parametrize(
    "setting, spawn", [("sparse", SPARSE_SPAWN_POSITION), ("very_sparse", VERY_SPARSE_SPAWN_POSITION)]
)
def test_sparse_settings_always_spawn_on_their_spot(make_env: Callable, setting: str, spawn: tuple) -> None:
    env = make_env(setting)
    angles = set()
    for seed in range(3):
        _, info = env.reset(seed=seed)
        assert math.dist(info["position"], spawn) < SPAWN_TOLERANCE
        angles.add(round(info["angle"]))
    assert len(angles) > 1  # the ENTER script still randomises the facing angle


def test_random_episode_is_truncated_after_2100_tics(dense_env: MyWayHomeEnv) -> None:
    dense_env.reset(seed=1)
    dense_env.action_space.seed(1)
    total_reward, steps = 0.0, 0
    while True:
        observation, reward, terminated, truncated, info = dense_env.step(dense_env.action_space.sample())
        total_reward += reward
        steps += 1
        if terminated or truncated:
            break
    assert (terminated, truncated, steps) == (False, True, 2100 // 4)
    assert info["tics"] == 2100 and info["success"] is False and info["is_success"] is False
    assert total_reward == pytest.approx(-0.0001 * 2100)  # the living reward, kept
    assert observation.std() > 0  # the engine timeout is off, so the last frame is a real one
    with pytest.raises(RuntimeError, match="reset"):
        dense_env.step(NOOP)


def _steer_to(target: tuple[float, float], info: dict) -> int:
    """Turn towards the target while more than 10 degrees off (ANGLE grows counter-clockwise), else walk."""
    x, y = info["position"]
    bearing = math.degrees(math.atan2(target[1] - y, target[0] - x))
    error = (bearing - info["angle"] + 180.0) % 360.0 - 180.0
    if abs(error) <= 10.0:
        return MOVE_FORWARD
    return TURN_LEFT if error > 0 else TURN_RIGHT


def test_scripted_run_reaches_the_armour(make_env: Callable, tmp_path) -> None:
    # Spawn on map spot 26, the one nearest the armour, straight up the same corridor.
    spots = read_map_geometry().spawn_spots
    nearest = min(spots, key=lambda tid: math.dist(spots[tid], ARMOUR_POSITION))
    env = make_env("dense", wad_path=patched_wad_path(nearest, 1, cache_dir=tmp_path))
    observation, info = env.reset(seed=0)
    assert math.dist(info["position"], spots[nearest]) < SPAWN_TOLERANCE
    rewards, frames = [], [observation]
    for _ in range(200):
        frame, reward, terminated, truncated, info = env.step(_steer_to(ARMOUR_POSITION, info))
        rewards.append(reward)
        frames.append(frame)
        if terminated or truncated:
            break
    assert terminated and not truncated
    # The last frame shows the final step's move (the tic before the pickup), not the step's first frame again.
    assert not np.array_equal(frames[-1], frames[-2])
    assert info["success"] is True and info["is_success"] is True  # the name SB3's EvalCallback reads
    # +1 plus the living reward of the tics run before the map exit ended the repeat (1 to 4).
    assert 1.0 - 0.0001 * 4 - 1e-9 <= rewards[-1] <= 1.0 - 0.0001 + 1e-9
    assert all(r == pytest.approx(-0.0004) for r in rewards[:-1])
    assert math.dist(info["position"], ARMOUR_POSITION) < 40  # the player touched the armour


def test_same_seed_gives_same_frames(make_env: Callable) -> None:
    first, second, other = make_env("dense"), make_env("dense"), make_env("dense")
    runs = []
    for env, seed in ((first, 7), (second, 7), (other, 8)):
        observation, info = env.reset(seed=seed)
        frames = [observation]
        for action in (MOVE_FORWARD, TURN_LEFT, MOVE_FORWARD):
            frames.append(env.step(action)[0])
        runs.append((np.stack(frames), info["position"], info["angle"]))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1:] == runs[1][1:]
    assert runs[0][1:] != runs[2][1:]  # another seed spawns elsewhere or facing elsewhere


def test_unseeded_resets_vary(dense_env: MyWayHomeEnv) -> None:
    dense_env.reset(seed=3)
    starts = set()
    for _ in range(4):
        _, info = dense_env.reset()
        starts.add((info["position"], round(info["angle"], 3)))
    assert len(starts) > 1


def test_sb3_and_gymnasium_env_checkers_pass(make_env: Callable) -> None:
    env = make_env("sparse")
    check_env(env, warn=True)
    gymnasium_check_env(env, skip_render_check=True)  # also checks that reset(seed=...) repeats


def test_render_gives_colour_frame(make_env: Callable) -> None:
    env = make_env("dense", render_mode="rgb_array", screen_resolution="RES_320X240")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert not np.array_equal(frame[..., 0], frame[..., 2])  # colour, not grey copied thrice


def test_render_without_render_mode_returns_none(dense_env: MyWayHomeEnv) -> None:
    dense_env.reset(seed=0)
    assert dense_env.render() is None


def test_observation_size_frame_skip_and_action_set_are_parameters(make_env: Callable) -> None:
    env = make_env("sparse", obs_size=(30, 40), frame_skip=2, actions=("TURN_LEFT", "MOVE_FORWARD+TURN_RIGHT"))
    assert env.observation_space.shape == (1, 30, 40)
    assert env.action_space.n == 2 and env.noop_action is None
    observation, info = env.reset(seed=0)
    assert observation.shape == (1, 30, 40)
    _, _, _, _, info_after = env.step(0)
    assert info_after["tics"] == 2
    assert info_after["angle"] != pytest.approx(info["angle"])  # TURN_LEFT turned
    assert info_after["position"] == pytest.approx(info["position"])  # and did not move


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"setting": "medium"}, "'dense', 'sparse', 'very_sparse'"),
        ({"actions": ("MOVE_FORWARD", "JUMPP")}, "JUMPP"),
        ({"actions": ()}, "non-empty"),
        ({"frame_skip": 0}, "frame_skip"),
        ({"obs_size": (42,)}, "obs_size"),
        ({"render_mode": "human"}, "render_mode"),
        ({"screen_resolution": "RES_1X1"}, "screen_resolution"),
    ],
)
def test_bad_arguments_are_rejected(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        MyWayHomeEnv(**kwargs)


def test_step_before_reset_and_bad_action(dense_env: MyWayHomeEnv, make_env: Callable) -> None:
    with pytest.raises(RuntimeError, match="reset"):
        make_env("dense").step(MOVE_FORWARD)
    dense_env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        dense_env.step(4)


def test_close_ends_the_engine_process(child_pids: Callable) -> None:
    before = child_pids()
    env = MyWayHomeEnv("sparse")
    engines = child_pids() - before
    assert len(engines) == 1
    env.close()
    env.close()  # a second close is harmless
    assert not engines & child_pids()
    with pytest.raises(RuntimeError, match="closed"):
        env.reset()


def test_crashed_engine_raises_runtime_error_naming_the_env(make_env: Callable, child_pids: Callable) -> None:
    before = child_pids()
    env = make_env("very_sparse")
    (engine,) = child_pids() - before
    env.reset(seed=0)
    os.kill(engine, signal.SIGKILL)
    time.sleep(0.1)
    with pytest.raises(RuntimeError, match=r"MyWayHomeEnv\(setting='very_sparse'.*ViZDoom engine"):
        for _ in range(10):
            env.step(MOVE_FORWARD)


def test_missing_vizdoom_says_how_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "vizdoom", None)  # makes `import vizdoom` raise ImportError
    with pytest.raises(ImportError, match="pip install vizdoom"):
        import_vizdoom()
    with pytest.raises(ImportError, match="pip install vizdoom"):
        MyWayHomeEnv("dense")


def test_the_engine_leaves_the_working_directory_alone(make_env: Callable, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    env = make_env("dense")
    env.reset(seed=0)
    env.step(0)
    env.close()
    assert list(tmp_path.iterdir()) == [] and os.getcwd() == str(tmp_path)
    assert (engine_home() / "_vizdoom.ini").is_file()  # the engine's ini and _vizdoom/ live in the cache


def test_living_reward_replaces_the_scenarios(make_env: Callable) -> None:
    env = make_env("very_sparse", living_reward=0.0)
    env.reset(seed=0)
    rewards = [env.step(NOOP)[1] for _ in range(3)]
    assert rewards == [0.0, 0.0, 0.0]  # the reference's env without the living penalty
    with pytest.raises(ValueError, match=r"living_reward must be a number \(reward per tic\), got 'none'"):
        MyWayHomeEnv("dense", living_reward="none")
