"""Fig. 3-style picture: the Action Representation Module's response maps for each action code."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch as th
from matplotlib.figure import Figure

from sb3_ar4e.curiosity import AR4EModule, CuriosityModule
from sb3_ar4e.envs import DEFAULT_ACTIONS
from sb3_ar4e.experiments.checkpoint_folders import MODULE_FILE, read_checkpoint_state, resolve_checkpoint
from sb3_ar4e.experiments.run_dir import RunDirError, read_run_config

#: The paper's names of MyWayHome's actions (Fig. 3 (a)-(d)).
ACTION_TITLES: dict[str, str] = {
    "MOVE_FORWARD": "move forward",
    "TURN_RIGHT": "turn right",
    "TURN_LEFT": "turn left",
    "NOOP": "no action",
}


def arm_responses(module: AR4EModule) -> np.ndarray:
    """The ARM's response to every action code, shape (n_codes, 8, h, w).

    :param module: a trained or untrained AR4E module
    """
    with th.no_grad():
        return module.forward_model.arm.responses().float().cpu().numpy()


def code_names(module: AR4EModule, actions: tuple[str, ...]) -> list[str]:
    """A title per ARM code: the env's actions, then "no action" when the module added its own code.

    :param module: the AR4E module
    :param actions: the env's action names
    """
    names = [ACTION_TITLES.get(action, action.lower()) for action in actions]
    if module.noop_action is None:
        names.append("no action (extra code)")
    return names


def plot_arm_responses(run_dir: str | os.PathLike, out_path: str | os.PathLike) -> Path | None:
    """Draw the 8 response maps of each action code of a run's AR4E module (its latest checkpoint).

    :param run_dir: an AR4E run directory
    :param out_path: the PNG to write
    :return: ``out_path``, or None for a run without an AR4E module (ICM, no curiosity)
    """
    config = read_run_config(run_dir)
    if config.method != "ar4e":
        return None
    checkpoint = resolve_checkpoint(run_dir)
    try:
        module = CuriosityModule.load(checkpoint / MODULE_FILE, device="cpu")
    except ValueError as error:
        raise RunDirError(f"{run_dir}: {error}") from error
    if not isinstance(module, AR4EModule):
        return None
    responses = arm_responses(module)
    names = code_names(module, tuple(config.env_kwargs.get("actions", DEFAULT_ACTIONS)))
    n_codes, n_channels = responses.shape[:2]
    figure = Figure(figsize=(1.25 * n_channels + 1.6, 1.35 * n_codes + 0.8), layout="constrained")
    axes = figure.subplots(n_codes, n_channels, squeeze=False)
    low, high = float(responses.min()), float(responses.max())
    image = None
    for code in range(n_codes):
        for channel in range(n_channels):
            axis = axes[code, channel]
            image = axis.imshow(responses[code, channel], cmap="viridis", vmin=low, vmax=high)
            axis.set_xticks([])
            axis.set_yticks([])
            if code == 0:
                axis.set_title(f"channel {channel + 1}", fontsize="small")
        axes[code, 0].set_ylabel(f"({'abcdefgh'[code]}) {names[code]}", fontsize="small")
    figure.colorbar(image, ax=axes, shrink=0.8, label="ARM response")
    step = read_checkpoint_state(checkpoint).num_timesteps
    height, width = responses.shape[2:]
    figure.suptitle(
        f"Action Representation Module responses, {Path(run_dir).name} at step {step:,}\n"
        f"rows: the action code fed in; columns: the {n_channels} output channels of the ARM's last conv "
        f"({height}x{width}, Conv2's grid), which join the frame's Conv2 features",
        fontsize="small",
    )
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out_path, dpi=110)
    return out_path
