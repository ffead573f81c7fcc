"""Does the reachability factor pay covering ground, or only moving? A frozen reachability network (a run's
checkpoint, or one trained here on uniform random actions or on an agent's) scores whole episodes of several policies
on the same setting: a run's own agent, a second agent, uniform random, forward-biased random (1/2 forward,
1/4 each turn) and always turning left. For each: the factor per step, map cells per episode, action shares.

    python docs/results/reachability_probe.py --novelty RUN[:STEP] --agent RUN[:STEP] [--second-agent RUN[:STEP]]
    python docs/results/reachability_probe.py --novelty random:40000 --agent RUN    # a network trained here
    python docs/results/reachability_probe.py --novelty agent:40000 --agent RUN     # ... on the agent's frames
    python docs/results/reachability_probe.py --novelty second-then-agent:20000 --agent RUN --second-agent RUN2
    python docs/results/reachability_probe.py --novelty random:40000 --agent RUN --revisit-share 0.5  # revisit labels
    python docs/results/reachability_probe.py --novelty random:40000 --reachable-steps 13 --unreachable-steps 40 ...
    python docs/results/reachability_probe.py --novelty RUN --agent RUN --percentile 100   # the memory's max
    python docs/results/reachability_probe.py --novelty RUN --agent RUN --pay visits   # 1 / sqrt(an entry's visits)
    python docs/results/reachability_probe.py --novelty second-then-agent:20000 --agent random:0.1,0.15,0.75,0 \
        --second-agent random:0.5,0.25,0.25,0 --setting very_sparse --moving-actions 0   # scripted agents, moves
    python docs/results/reachability_probe.py ... --moving-actions 0 --moves-for negatives   # only negatives in moves

RUN:STEP names a checkpoint folder (step-000STEP); a bare RUN its latest; ``random:P0,P1,...`` a scripted agent that
draws each action with these probabilities, in the env's action order (``--setting`` and ``--task`` then name the
envs, which a run's agent takes from its run). ``random:STEPS`` and ``agent:STEPS``
train a fresh network here for STEPS env steps, on uniform random actions or on the ``--agent``'s;
``second-then-agent:STEPS`` on the ``--second-agent``'s for STEPS, then the ``--agent``'s for STEPS (a network that
learned on a searching agent, then meets its agent spinning; ``--history`` sets how many frames per env its pairs
come from). The network
does not train while it scores (updates=0), so every policy meets the same one; each env starts a fresh episodic
memory per episode.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
import torch as th

from sb3_ar4e.curiosity.reachability import EpisodicReachability
from sb3_ar4e.envs import SETTINGS
from sb3_ar4e.experiments.builders import make_env
from sb3_ar4e.experiments.checkpoints import checkpoint_name, load_checkpoint, resolve_checkpoint
from sb3_ar4e.experiments.config import TrainConfig
from sb3_ar4e.experiments.coverage import DEFAULT_CELL_SIZE
from sb3_ar4e.experiments.fields import TASKS
from sb3_ar4e.experiments.run_dir import read_run_config
from sb3_ar4e.experiments.signals import sigterm_as_interrupt

Policy = Callable[[np.ndarray, object, np.ndarray], tuple[np.ndarray, object]]


def checkpoint_of(spec: str) -> tuple[Path, Path]:
    """:return: (run directory, checkpoint folder) of ``RUN`` or ``RUN:STEP``"""
    run, _, step = spec.partition(":")
    return Path(run), resolve_checkpoint(Path(run) / "checkpoints" / checkpoint_name(int(step)) if step else run)


def agent_policy(spec: str, rng: np.random.Generator, n_envs: int) -> Policy:
    """The sampled actions of a run's checkpointed agent, its LSTM state carried, or of ``random:P0,P1,...``."""
    if spec.startswith("random:"):
        return random_policy([float(p) for p in spec.removeprefix("random:").split(",")], rng, n_envs)
    run, folder = checkpoint_of(spec)
    model, _ = load_checkpoint(folder, read_run_config(run), None, None, restore_rng=False)
    return lambda obs, state, starts: model.predict(obs, state=state, episode_start=starts, deterministic=False)


def random_policy(probabilities: list[float], rng: np.random.Generator, n_envs: int) -> Policy:
    """Actions drawn independently with these probabilities (in the env's action order)."""
    p = np.asarray(probabilities, dtype=float) / np.sum(probabilities)
    return lambda obs, state, starts: (rng.choice(len(p), size=n_envs, p=p), None)


def step_factor(novelty: EpisodicReachability, venv, actions: np.ndarray):  # noqa: ANN001, ANN201
    """Step the envs and score s_t+1 (the terminal frame at an episode's end)."""
    obs, _, dones, infos = venv.step(actions)
    frames = np.stack([info["terminal_observation"] if d else o for o, d, info in zip(obs, dones, infos, strict=True)])
    return obs, dones, infos, novelty.factor(novelty.codes(None, frames, actions=actions), np.flatnonzero(dones))


def trained_on(venv, policies: list[Policy], steps: int, seed: int, **settings: int) -> EpisodicReachability:  # noqa: ANN001
    """A fresh network trained as ``--preset search`` trains it (4 updates per 20 steps at 1e-3) on the frames
    of each policy's episodes in turn, ``steps`` env steps each.

    :param settings: further :class:`EpisodicReachability` settings (``reachable_steps``, ``unreachable_steps``,
        ``history``, ``revisit_share``, ``moving_actions``, ``moves_for``)
    """
    novelty = EpisodicReachability(updates=4, learning_rate=1e-3, seed=seed, **settings)
    for policy in policies:
        obs, state, starts = venv.reset(), None, np.ones(venv.num_envs, dtype=bool)
        for _ in range(steps // venv.num_envs):
            actions, state = policy(obs, state, starts)
            obs, starts, _, _ = step_factor(novelty, venv, np.asarray(actions).reshape(-1))
        statistics = novelty.pop_statistics()
        revisits = f", negatives relabelled {statistics['revisits']:.2f}" if "revisits" in statistics else ""
        print(f"trained here: {novelty.n_updates} updates, pair accuracy {statistics.get('accuracy', 0):.2f}{revisits}")
    return novelty


def score(novelty: EpisodicReachability, venv, policy: Policy, episodes_per_env: int) -> dict[str, float]:  # noqa: ANN001
    """Factor per step, cells per episode and action shares over ``episodes_per_env`` episodes of each env."""
    n_envs = venv.num_envs
    obs, state, starts = venv.reset(), None, np.ones(n_envs, dtype=bool)
    novelty.reset()
    factor_sum, length = np.zeros(n_envs), np.zeros(n_envs, dtype=np.int64)
    cells: list[set[tuple[int, int]]] = [set() for _ in range(n_envs)]
    finished, totals, lengths, covered = np.zeros(n_envs, dtype=np.int64), [], [], []
    actions_taken = np.zeros(venv.action_space.n)
    while finished.min() < episodes_per_env:
        actions, state = policy(obs, state, starts)
        actions = np.asarray(actions).reshape(-1)
        np.add.at(actions_taken, actions, 1)
        obs, dones, infos, factors = step_factor(novelty, venv, actions)
        factor_sum += factors
        length += 1
        for i, info in enumerate(infos):
            x, y = info["position"]
            cells[i].add((int(x // DEFAULT_CELL_SIZE), int(y // DEFAULT_CELL_SIZE)))
            if dones[i]:
                if finished[i] < episodes_per_env:
                    totals.append(factor_sum[i]), lengths.append(length[i]), covered.append(len(cells[i]))
                finished[i] += 1
                factor_sum[i], length[i], cells[i] = 0.0, 0, set()
        starts = dones
    return {
        "factor_per_step": float(np.sum(totals) / np.sum(lengths)),
        "episode_length": float(np.mean(lengths)),
        "cells": float(np.mean(covered)),
        **{f"share_{i}": float(n / actions_taken.sum()) for i, n in enumerate(actions_taken)},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--novelty",
        required=True,
        help="RUN[:STEP] whose network scores, or random:STEPS / agent:STEPS / second-then-agent:STEPS (trained "
        "here on uniform actions / on the agent's / on the second agent's, then the agent's)",
    )
    parser.add_argument(
        "--agent",
        required=True,
        help="RUN[:STEP]: its agent, and its setting the envs'; or random:P0,P1,... (a scripted agent)",
    )
    parser.add_argument("--second-agent", help="RUN[:STEP] or random:P0,P1,... of another agent to score")
    parser.add_argument(
        "--setting", choices=SETTINGS, default="sparse", help="the envs' setting for a scripted --agent"
    )
    parser.add_argument("--task", choices=TASKS, default="mywayhome", help="the envs' task for a scripted --agent")
    parser.add_argument("--episodes", type=int, default=1, help="episodes per env and policy (8 envs)")
    parser.add_argument("--seed", type=int, default=4242, help="seed of the envs and the random policies")
    parser.add_argument("--reachable-steps", type=int, default=5, help="k of a network trained here")
    parser.add_argument("--unreachable-steps", type=int, default=25, help="its negatives' least gap")
    parser.add_argument("--history", type=int, default=300, help="frames per env its pairs come from")
    parser.add_argument("--revisit-share", type=float, help="its revisit_share (default: none, no revisits relabelled)")
    parser.add_argument(
        "--moving-actions",
        type=int,
        nargs="+",
        help="its moving_actions: pairs are as far apart as their steps that took one (default: every step)",
    )
    parser.add_argument(
        "--moves-for",
        choices=EpisodicReachability.MOVES_FOR,
        default="both",
        help="with --moving-actions, the labels counted in moves: both, or only the negatives (default: both)",
    )
    parser.add_argument(
        "--percentile",
        type=float,
        help="score with this percentile of the memory's similarities (default: the network's own, 90)",
    )
    parser.add_argument(
        "--pay",
        choices=EpisodicReachability.PAYS,
        help="score with what this factor pays (default: the network's own, similarity)",
    )
    args = parser.parse_args()
    th.set_num_threads(1)
    if args.agent.startswith("random:"):
        config = TrainConfig(setting=args.setting, task=args.task)
    else:
        config = read_run_config(checkpoint_of(args.agent)[0])
    venv = make_env(config, None, 8, args.seed)
    try:
        names = list(venv.get_attr("action_names", indices=[0])[0])
        rng = np.random.default_rng(args.seed)
        n_envs = venv.num_envs
        agent = partial(agent_policy, rng=rng, n_envs=n_envs)
        source, _, steps = args.novelty.partition(":")
        if source in ("random", "agent", "second-then-agent"):  # a network trained here
            if source == "second-then-agent" and not args.second_agent:
                parser.error("--novelty second-then-agent:STEPS needs --second-agent")
            settings = {
                "reachable_steps": args.reachable_steps,
                "unreachable_steps": args.unreachable_steps,
                "history": args.history,
                "revisit_share": args.revisit_share,
                "moving_actions": args.moving_actions,
                "moves_for": args.moves_for,
            }
            if source == "random":
                teachers = [random_policy([1.0] * len(names), rng, n_envs)]
            elif source == "agent":
                teachers = [agent(args.agent)]
            else:
                teachers = [agent(args.second_agent), agent(args.agent)]
            novelty = trained_on(venv, teachers, int(steps), args.seed, **settings)
        else:
            novelty = EpisodicReachability()
            novelty.set_state(th.load(checkpoint_of(args.novelty)[1] / "novelty.pt", weights_only=False))
        novelty.updates = 0  # frozen: every policy meets the same network
        if args.percentile is not None:
            novelty.percentile = args.percentile
        if args.pay is not None:
            novelty.pay = args.pay
        forward = [0.5 if n == "MOVE_FORWARD" else 0.25 if n.startswith("TURN") else 0.0 for n in names]
        policies = {"agent": agent(args.agent)}
        if args.second_agent:
            policies["second agent"] = agent(args.second_agent)
        policies |= {
            "uniform random": random_policy([1.0] * len(names), rng, n_envs),
            "forward-biased": random_policy(forward, rng, n_envs),
            "left only": lambda obs, state, starts: (np.full(n_envs, names.index("TURN_LEFT")), None),
        }
        print(f"novelty {args.novelty} | agent {args.agent} | second agent {args.second_agent}")
        print("| policy | factor per step | episode length | cells per episode | " + " | ".join(names) + " |")
        print("|---" * (4 + len(names)) + "|")
        for name, policy in policies.items():
            row = score(novelty, venv, policy, args.episodes)
            shares = " | ".join(f"{row[f'share_{i}']:.2f}" for i in range(len(names)))
            measured = f"{row['factor_per_step']:.3f} | {row['episode_length']:.0f} | {row['cells']:.1f}"
            print(f"| {name} | {measured} | {shares} |", flush=True)
    finally:
        venv.close()


if __name__ == "__main__":
    with sigterm_as_interrupt():  # a killed probe closes its engines too
        main()
