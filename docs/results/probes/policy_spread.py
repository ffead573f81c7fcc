"""Is a trained policy state-dependent? Runs a run's latest checkpoint on its own env for a while and reports
each action's mean probability and its spread over the states met, the 99th percentile of the largest action
probability, and the spread of the value. A mean entropy near ln 4 can hide a policy that decides in a few
states: this shows it.

    python docs/results/probes/policy_spread.py /work/runs/none-dense-lr7e-4-eps1e-8-s0 --steps 300
"""

from __future__ import annotations

import argparse

import numpy as np
import torch as th

from sb3_ar4e.experiments.builders import make_curiosity_module, make_env, make_training_env
from sb3_ar4e.experiments.checkpoints import latest_checkpoint, load_checkpoint
from sb3_ar4e.experiments.run_dir import read_run_config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", help="a run directory with checkpoints")
    parser.add_argument("--steps", type=int, default=300, help="vec-env steps (each steps every env)")
    parser.add_argument("--seed", type=int, default=123, help="seed of the envs (not the run's)")
    args = parser.parse_args()
    th.set_num_threads(1)

    config = read_run_config(args.run).resolved()
    venv = make_env(config, seed=args.seed)
    module = make_curiosity_module(config, venv)
    env = make_training_env(config, venv, module)
    model, _ = load_checkpoint(latest_checkpoint(args.run), config, env, module, restore_rng=False)
    policy, n_envs = model.policy, env.num_envs
    # the policy's own LSTM states, zero at the start of each env's first episode
    zeros = th.zeros(policy.lstm_actor.num_layers, n_envs, policy.lstm_actor.hidden_size)
    states, starts = (zeros, zeros.clone()), th.ones(n_envs)
    observations = env.reset()
    probabilities, values, successes = [], [], 0
    try:
        for _ in range(args.steps):
            with th.no_grad():
                tensor = policy.obs_to_tensor(observations)[0]
                distribution, next_states = policy.get_distribution(tensor, states, starts)
                values.append(policy.predict_values(tensor, states, starts).numpy().ravel())
                actions = distribution.sample()
            probabilities.append(distribution.distribution.probs.numpy())
            states = next_states
            observations, _, dones, infos = env.step(actions.numpy())
            successes += sum(bool(info.get("is_success")) for info, done in zip(infos, dones, strict=True) if done)
            starts = th.as_tensor(dones, dtype=th.float32)
    finally:
        env.close()
    probabilities, values = np.concatenate(probabilities), np.concatenate(values)
    print(f"{args.run}: {args.steps * n_envs} steps, {successes} successes")
    print("mean probability per action", probabilities.mean(0).round(3))
    print("spread over states per action", probabilities.std(0).round(4))
    print("largest action probability, 99th percentile", np.quantile(probabilities.max(1), 0.99).round(3))
    print(
        "value: mean",
        values.mean().round(4),
        "std",
        values.std().round(4),
        "1st/99th percentiles",
        np.quantile(values, [0.01, 0.99]).round(4),
    )


if __name__ == "__main__":
    main()
