"""Fig. 6 of the paper on one setting: AR4E, ICM and the agent without curiosity (the paper's A3C), a few
seeds each, then the learning curves, ARM responses and exploration maps.

    python examples/compare_methods.py --setting dense --timesteps 20000 --seeds 0 1
"""

import argparse

from sb3_ar4e.experiments import TrainConfig, plot_runs, summarize_episodes, train

parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--setting", default="dense", choices=["dense", "sparse", "very_sparse"])
parser.add_argument("--timesteps", type=int, default=20_000)
parser.add_argument("--seeds", type=int, nargs="+", default=[0])
parser.add_argument("--logdir", default="runs")
parser.add_argument("--out", default="plots/compare")
args = parser.parse_args()

runs = []
for method in ("ar4e", "icm", "none"):
    for seed in args.seeds:
        # train's default preset (search) for each method: the run without curiosity takes no module field
        config = TrainConfig.from_preset(
            method=method, setting=args.setting, seed=seed, total_timesteps=args.timesteps, logdir=args.logdir
        )
        runs.append(train(config))

print(f"\nsuccess ratio over training episodes ({args.setting}, {args.timesteps:,} steps):")
for run_dir in runs:
    summary = summarize_episodes(run_dir / "episodes.csv")
    print(f"  {run_dir.name:>20}: {100 * summary['success_ratio']:5.1f}% of {summary['episodes']} episodes")
for path in plot_runs(runs, args.out):
    print("picture:", path)
