"""Table II of the paper: pre-train AR4E on intrinsic rewards only, then fine-tune it on the sparse setting
with eta = 1, next to a run trained from scratch.

    python examples/pretrain_then_finetune.py --pretrain-steps 10000 --timesteps 10000
"""

import argparse

from sb3_ar4e.experiments import TrainConfig, plot_runs, summarize_episodes, train

parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--pretrain-steps", type=int, default=10_000)
parser.add_argument("--timesteps", type=int, default=10_000, help="fine-tuning (and from-scratch) steps")
parser.add_argument("--logdir", default="runs")
args = parser.parse_args()

# 1. Self-supervised pre-training: the agent sees r_i only, no extrinsic reward.
pretrained = train(
    TrainConfig(setting="sparse", intrinsic_only=True, total_timesteps=args.pretrain_steps, logdir=args.logdir)
)
# 2. Fine-tuning from the pre-trained policy and module; eta defaults to a tenth with init_from (paper: 10 -> 1).
finetuned = train(
    TrainConfig(setting="sparse", init_from=str(pretrained), total_timesteps=args.timesteps, logdir=args.logdir)
)
# 3. The "0 (from scratch)" row.
scratch = train(TrainConfig(setting="sparse", total_timesteps=args.timesteps, logdir=args.logdir))

for name, run_dir in (("from scratch", scratch), (f"{args.pretrain_steps} pre-training steps", finetuned)):
    summary = summarize_episodes(run_dir / "episodes.csv")
    print(f"{name:>28}: success ratio {100 * summary['success_ratio']:.2f} +/- {100 * summary['success_std']:.2f} %")
print("curves:", plot_runs([scratch, finetuned], "plots/pretrain", kinds=["curves"])[0])
