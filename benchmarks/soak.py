"""Soak: one long ``train`` run with the trainer's resident memory and CPU time sampled every minute, then a
check that no ViZDoom engine outlived it. Linux only (reads ``/proc``).

Usage::

    python benchmarks/soak.py --interval 60 --csv soak.csv -- --method ar4e --setting sparse \\
        --timesteps 1000000 --logdir /tmp/soak --name soak-ar4e

Everything after ``--`` goes to ``python -m sb3_ar4e train``, whose output goes to ``--log``. The report
gives the peak RSS of the trainer and of its engines, and the slope of the trainer's RSS after ``--warmup``
minutes (a least-squares line, in MB per hour and per 100k steps): flat means no leak. It also gives the
cores kept busy after the warm-up (CPU seconds of the trainer and of its engines per wall second): on a
machine of N cores, N busy means the run is bound by compute, not by waiting. A resumed run (``--resume``)
works the same way.
"""

from __future__ import annotations

import argparse
import csv
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

PAGE_KB = os.sysconf("SC_PAGE_SIZE") // 1024
CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def rss_mb(pid: int) -> float:
    """Resident memory of a process in MB (0 once it is gone)."""
    try:
        with open(f"/proc/{pid}/statm") as statm:
            return int(statm.read().split()[1]) * PAGE_KB / 1024
    except (OSError, IndexError, ValueError):
        return 0.0


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU time a process has used, in seconds (None once it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(") ", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS  # utime and stime, fields 14 and 15 of stat
    except (OSError, IndexError, ValueError):
        return None


def children(pid: int) -> set[int]:
    """Live child processes of ``pid`` (the engines it started)."""
    found: set[int] = set()
    for path in Path(f"/proc/{pid}/task").glob("*/children"):
        try:
            found.update(int(child) for child in path.read_text().split())
        except OSError:
            continue
    return found


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie counts as gone)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    except (OSError, IndexError):
        return False


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--interval", type=float, default=60.0, help="seconds between samples (default: 60)")
    parser.add_argument("--warmup", type=float, default=5.0, help="minutes left out of the slope (default: 5)")
    parser.add_argument("--csv", type=Path, default=None, help="also write the samples there")
    parser.add_argument("--log", type=Path, default=Path("soak-train.log"), help="the trainer's output")
    parser.add_argument("train_args", nargs=argparse.REMAINDER, help="-- then the arguments of `train`")
    args = parser.parse_args()
    train_args = args.train_args[1:] if args.train_args[:1] == ["--"] else args.train_args
    if not train_args:
        parser.error("give the train arguments after --, e.g. -- --method ar4e --timesteps 1000000")

    command = [sys.executable, "-m", "sb3_ar4e", "train", "--progress", "lines", *train_args]
    with open(args.log, "w") as log:
        process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
    # (minutes, step, trainer MB, engines MB, trainer CPU s, engines CPU s)
    samples: list[tuple[float, int, float, float, float, float]] = []
    engines: set[int] = set()
    engine_cpu: dict[int, float] = {}  # the last reading of each engine, kept once it has exited
    start, next_sample = time.monotonic(), 0.0
    while process.poll() is None:
        engines |= children(process.pid)
        now = time.monotonic() - start
        if now >= next_sample:
            steps = re.findall(r"^step (\d+)/", args.log.read_text(), flags=re.MULTILINE)
            step = int(steps[-1]) if steps else 0
            for pid in engines:
                seconds = cpu_seconds(pid)
                if seconds is not None:
                    engine_cpu[pid] = seconds
            trainer_mb, trainer_cpu = rss_mb(process.pid), cpu_seconds(process.pid)
            if trainer_mb == 0.0 or trainer_cpu is None:  # it exited between poll() and now: no sample
                break
            engines_mb = sum(rss_mb(pid) for pid in engines)
            samples.append((now / 60, step, trainer_mb, engines_mb, trainer_cpu, sum(engine_cpu.values())))
            print(f"{now / 60:6.1f} min  step {step:>9,}  trainer {samples[-1][2]:6.0f} MB", flush=True)
            next_sample += args.interval
        time.sleep(1.0)
    process.wait()
    time.sleep(2.0)  # the engines get a moment to exit after the trainer
    left = sorted(pid for pid in engines if alive(pid))

    if args.csv is not None:
        with open(args.csv, "w", newline="") as file:
            writer = csv.writer(file)
            writer.writerow(["minutes", "step", "trainer_rss_mb", "engines_rss_mb", "trainer_cpu_s", "engines_cpu_s"])
            writer.writerows(samples)
    columns = (np.array(column) for column in zip(*samples, strict=True))
    minutes, steps, trainer, engine_mb, trainer_cpu_s, engines_cpu_s = columns
    settled = minutes >= args.warmup
    print(f"\nexit status {process.returncode}; {len(samples)} samples over {minutes[-1]:.1f} min, {steps[-1]:,} steps")
    print(f"peak RSS: trainer {trainer.max():.0f} MB, engines {engine_mb.max():.0f} MB ({len(engines)} processes)")
    if settled.sum() >= 3:
        per_minute = np.polyfit(minutes[settled], trainer[settled], 1)[0]
        per_step = np.polyfit(steps[settled], trainer[settled], 1)[0] if np.ptp(steps[settled]) else float("nan")
        print(
            f"trainer RSS after {args.warmup:g} min: {trainer[settled].min():.0f}-{trainer[settled].max():.0f} MB, "
            f"slope {per_minute * 60:+.1f} MB/hour, {per_step * 1e5:+.2f} MB per 100k steps"
        )
        wall = (minutes[settled][-1] - minutes[settled][0]) * 60
        busy = [np.ptp(cpu[settled]) / wall for cpu in (trainer_cpu_s, engines_cpu_s)]
        print(
            f"cores busy after {args.warmup:g} min: {sum(busy):.2f} of {os.cpu_count()} "
            f"(trainer {busy[0]:.2f}, engines {busy[1]:.2f})"
        )
    else:
        print("too few samples after the warm-up for a slope")
    print(f"engines left running: {len(left)}" + (f" ({left})" if left else ""))
    return 0 if process.returncode == 0 and not left else 1


if __name__ == "__main__":
    sys.exit(main())
