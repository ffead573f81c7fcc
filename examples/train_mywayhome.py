"""Train one agent on VizDoom MyWayHome, evaluate it and draw its pictures, with the Python API.

python examples/train_mywayhome.py --method ar4e --setting dense --timesteps 20000
"""

import argparse

from sb3_ar4e.experiments import TrainConfig, evaluate_run, plot_runs, summarize_episodes, train

parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--method", default="ar4e", choices=["ar4e", "icm", "none"])
parser.add_argument("--setting", default="dense", choices=["dense", "sparse", "very_sparse"])
parser.add_argument("--timesteps", type=int, default=20_000)
parser.add_argument("--logdir", default="runs")
args = parser.parse_args()

# Every other field is train's default: --preset search over TrainConfig's fields (TrainConfig(...) alone is
# --preset base, the paper's agent with the reward remedies); n_envs=8 suits a laptop.
config = TrainConfig.from_preset(
    method=args.method, setting=args.setting, total_timesteps=args.timesteps, logdir=args.logdir
)
run_dir = train(config)

training = summarize_episodes(run_dir / "episodes.csv")
print(f"training episodes: {training['episodes']}, success ratio {100 * training['success_ratio']:.1f}%")
print(evaluate_run(run_dir, n_episodes=10).describe())
for path in plot_runs([run_dir], "plots"):
    print("picture:", path)
