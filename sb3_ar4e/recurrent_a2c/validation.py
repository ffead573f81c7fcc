"""Checks of RecurrentA2C's arguments, with errors that name what was expected."""

from __future__ import annotations

from typing import Any

from gymnasium import spaces
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

from sb3_ar4e.recurrent_a2c.buffers import RecurrentSequenceRolloutBuffer, whole_sequence_batch_sizes
from sb3_ar4e.recurrent_a2c.intrinsic_returns import INTRINSIC_RETURNS

SUPPORTED_OBSERVATION_SPACES = (spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary)
SUPPORTED_ACTION_SPACES = (spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary)


def _names(space_types: tuple[type[spaces.Space], ...]) -> str:
    return ", ".join(space_type.__name__ for space_type in space_types)


def check_arguments(policy: Any, policy_aliases: dict[str, Any], n_steps: int, rollout_buffer_class: type) -> None:
    """Raise a ValueError for a non-recurrent policy, ``n_steps < 1`` or a foreign rollout buffer class.

    :param policy: a policy name or class
    :param policy_aliases: the accepted policy names
    :param n_steps: steps per env in a rollout
    :param rollout_buffer_class: the rollout buffer class
    """
    expected = f"one of {sorted(policy_aliases)} or a RecurrentActorCriticPolicy subclass"
    is_recurrent_class = isinstance(policy, type) and issubclass(policy, RecurrentActorCriticPolicy)
    if not (policy in policy_aliases if isinstance(policy, str) else is_recurrent_class):
        raise ValueError(f"RecurrentA2C needs a recurrent policy: {expected}; got {policy!r}")
    if n_steps < 1:
        raise ValueError(f"RecurrentA2C needs n_steps >= 1 (steps per env in a rollout), got {n_steps}")
    if not issubclass(rollout_buffer_class, RecurrentSequenceRolloutBuffer):
        raise ValueError(f"RecurrentA2C needs a RecurrentSequenceRolloutBuffer subclass, got {rollout_buffer_class}")


def check_spaces(observation_space: spaces.Space, action_space: spaces.Space) -> None:
    """Raise a ValueError for an observation or action space RecurrentA2C does not support (e.g. Dict).

    :param observation_space: the env's observation space
    :param action_space: the env's action space
    """
    if not isinstance(observation_space, SUPPORTED_OBSERVATION_SPACES):
        raise ValueError(
            f"RecurrentA2C supports {_names(SUPPORTED_OBSERVATION_SPACES)} observation spaces, got {observation_space}"
        )
    if not isinstance(action_space, SUPPORTED_ACTION_SPACES):
        raise ValueError(f"RecurrentA2C supports {_names(SUPPORTED_ACTION_SPACES)} action spaces, got {action_space}")


def check_batch_size(batch_size: int | None, n_steps: int, n_envs: int) -> None:
    """Raise a ValueError unless ``batch_size`` is None or whole env sequences that divide the rollout.

    :param batch_size: samples per gradient step (None: the whole rollout)
    :param n_steps: steps per env in a rollout (the length of a sequence)
    :param n_envs: envs, i.e. sequences in a rollout
    """
    if batch_size is None:
        return
    whole = whole_sequence_batch_sizes(n_steps, n_envs)
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size not in whole:
        raise ValueError(
            f"RecurrentA2C's batch_size must be None (the whole rollout) or whole env sequences of n_steps={n_steps} "
            f"that divide the {n_envs} envs' rollout: one of {whole}; got {batch_size!r}"
        )


#: What self-imitation's returns are of: the reward the policy trains on, or the env's own.
SELF_IMITATION_REWARDS: tuple[str, ...] = ("total", "extrinsic")
#: Which sequences self-imitation keeps and replays (see SelfImitationBuffer).
SELF_IMITATION_REPLAYS: tuple[str, ...] = ("beating", "rewarded")


def check_intrinsic_returns(intrinsic_returns: str, sil_updates: int, sil_reward: str) -> None:
    """Raise a ValueError for an unknown kind of intrinsic return, or continuing returns with self-imitation of
    the total return (whose value, the critic's, would then be of r_i alone).

    :param intrinsic_returns: one of :data:`~sb3_ar4e.recurrent_a2c.intrinsic_returns.INTRINSIC_RETURNS`
    :param sil_updates: self-imitation gradient steps per rollout
    :param sil_reward: what self-imitation's returns are of
    """
    if intrinsic_returns not in INTRINSIC_RETURNS:
        raise ValueError(
            f"RecurrentA2C's intrinsic_returns must be one of {INTRINSIC_RETURNS}, got {intrinsic_returns!r}"
        )
    if intrinsic_returns == "continuing" and sil_updates > 0 and sil_reward != "extrinsic":
        raise ValueError(
            "RecurrentA2C's intrinsic_returns='continuing' makes the critic a value of r_i alone, which "
            f"self-imitation of sil_reward={sil_reward!r} cannot compare its returns with: use "
            "sil_reward='extrinsic'"
        )


def has_extrinsic_value_head(sil_updates: int, sil_reward: str, intrinsic_returns: str) -> bool:
    """:return: whether RecurrentA2C gives r_e a value head of its own (self-imitation of r_e, or continuing
        intrinsic returns)

    :param sil_updates: self-imitation gradient steps per rollout
    :param sil_reward: what self-imitation's returns are of
    :param intrinsic_returns: one of :data:`~sb3_ar4e.recurrent_a2c.intrinsic_returns.INTRINSIC_RETURNS`
    """
    return (sil_updates > 0 and sil_reward == "extrinsic") or intrinsic_returns == "continuing"


def check_extrinsic_gamma(extrinsic_gamma: float | None, has_extrinsic_head: bool) -> None:
    """Raise a ValueError for an ``extrinsic_gamma`` outside (0, 1], or one given where r_e has no value head of
    its own to discount for.

    :param extrinsic_gamma: the discount of r_e's own returns (None: gamma)
    :param has_extrinsic_head: whether the run has a value head of r_e (``sil_reward="extrinsic"`` with
        self-imitation on, or ``intrinsic_returns="continuing"``)
    """
    if extrinsic_gamma is None:
        return
    if (
        isinstance(extrinsic_gamma, bool)
        or not isinstance(extrinsic_gamma, (int, float))
        or not 0 < extrinsic_gamma <= 1
    ):
        raise ValueError(f"RecurrentA2C's extrinsic_gamma must be a number in (0, 1] or None, got {extrinsic_gamma!r}")
    if not has_extrinsic_head:
        raise ValueError(
            "RecurrentA2C's extrinsic_gamma discounts the returns of r_e's own value head, which only "
            "sil_reward='extrinsic' (with sil_updates > 0) or intrinsic_returns='continuing' has: set one of "
            "them, or change gamma instead"
        )


def check_self_imitation_replay(timeout_bootstrap: bool, replay: str) -> None:
    """Raise a ValueError for a ``sil_timeout_bootstrap`` that is not a bool, an unknown ``sil_replay``, or
    ``sil_replay="rewarded"`` with the bootstrap (which would count the value's estimate as a reward).

    :param timeout_bootstrap: whether the returns of a timed-out episode take the value's bootstrap
    :param replay: one of :data:`SELF_IMITATION_REPLAYS`
    """
    if not isinstance(timeout_bootstrap, bool):
        raise ValueError(f"RecurrentA2C's sil_timeout_bootstrap must be True or False, got {timeout_bootstrap!r}")
    if replay not in SELF_IMITATION_REPLAYS:
        raise ValueError(f"RecurrentA2C's sil_replay must be one of {SELF_IMITATION_REPLAYS}, got {replay!r}")
    if replay == "rewarded" and timeout_bootstrap:
        raise ValueError(
            "RecurrentA2C's sil_replay='rewarded' keeps the sequences with a positive reward ahead, and the timeout "
            "bootstrap would count the value's own estimate at a time limit as one: set sil_timeout_bootstrap=False"
        )


def _check_count(name: str, value: int, meaning: str) -> None:
    """Raise a ValueError naming ``name`` unless ``value`` is an int >= 0 (a bool is refused)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"RecurrentA2C's {name} must be an int >= 0 ({meaning}), got {value!r}")


def check_self_imitation(
    updates: int,
    batch_size: int,
    buffer_size: int,
    n_steps: int,
    reward: str = "total",
    learning_starts: int = 0,
    timeout_bootstrap: bool = True,
    replay: str = "beating",
) -> None:
    """Raise a ValueError for a negative number of self-imitation updates or start step, an unknown reward,
    or (when they are on) a batch that is not whole sequences of ``n_steps`` or a buffer smaller than one batch.

    :param updates: self-imitation gradient steps per rollout (0: off)
    :param batch_size: replayed transitions per step
    :param buffer_size: transitions the self-imitation buffer keeps
    :param n_steps: steps per env in a rollout (the length of a replayed sequence)
    :param reward: one of :data:`SELF_IMITATION_REWARDS`
    :param learning_starts: env steps before the first self-imitation step
    :param timeout_bootstrap: whether the returns of a timed-out episode take the value's bootstrap
    :param replay: one of :data:`SELF_IMITATION_REPLAYS`
    """
    _check_count("sil_updates", updates, "0: no self-imitation")
    if reward not in SELF_IMITATION_REWARDS:
        raise ValueError(f"RecurrentA2C's sil_reward must be one of {SELF_IMITATION_REWARDS}, got {reward!r}")
    _check_count("sil_learning_starts", learning_starts, "env steps before self-imitation starts")
    check_self_imitation_replay(timeout_bootstrap, replay)
    if updates == 0:
        return
    if not isinstance(batch_size, int) or batch_size < n_steps or batch_size % n_steps:
        raise ValueError(
            f"RecurrentA2C's sil_batch_size replays whole sequences of n_steps={n_steps}: a positive multiple of "
            f"{n_steps}; got {batch_size!r}"
        )
    if not isinstance(buffer_size, int) or buffer_size < batch_size:
        raise ValueError(
            f"RecurrentA2C's sil_buffer_size must hold at least one batch (sil_batch_size={batch_size}); "
            f"got {buffer_size!r}"
        )
