"""TrainConfig: every setting of one training run, with the paper's values as defaults where it gives them."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sb3_ar4e.envs import normalize_setting
from sb3_ar4e.experiments.config_checks import check_config, check_field_types
from sb3_ar4e.experiments.fields import (
    ALGORITHMS,
    CURIOSITY_FIELDS,
    DEFAULT_LOSSES,
    LABELLED_FIELDS,
    METHODS,
    RESUMABLE_FIELDS,
    TASKS,
    canonical_choice,
    canonical_loss_row,
)
from sb3_ar4e.experiments.labels import run_label
from sb3_ar4e.experiments.presets import ADDED_FIELDS, PRESETS, TIED_FIELDS, default_preset, with_preset

#: The paper's curiosity values per method: AR4E (V.B: beta 0.4, eta 10; eta 1 when fine-tuning) and ICM's
#: reference implementation (beta 0.2, eta 0.01).
METHOD_DEFAULTS: dict[str, dict[str, float]] = {
    "ar4e": {"beta": 0.4, "eta": 10.0, "eta_finetune": 1.0},
    "icm": {"beta": 0.2, "eta": 0.01, "eta_finetune": 0.01},
}
#: eta of a normalised reward (``normalize_reward`` set): the mean r_i per step, against +1 at the goal; a
#: tenth of it when fine-tuning, as the paper's eta goes from 10 to 1.
NORMALIZED_ETA = 0.01


class ConfigMismatchError(ValueError):
    """A run is resumed with a config that differs from the one it was made with.

    :param differences: field -> (the run's value, the requested value)
    :param run_dir: the run being resumed
    """

    def __init__(self, differences: dict[str, tuple[Any, Any]], run_dir: str | Path) -> None:
        self.differences = differences
        lines = "\n".join(f"  {name}: run has {old!r}, requested {new!r}" for name, (old, new) in differences.items())
        super().__init__(
            f"cannot resume {run_dir}: its config differs in {len(differences)} field(s):\n{lines}\n"
            f"Only {', '.join(sorted(RESUMABLE_FIELDS))} may change on a resume; start a new run for the rest."
        )


@dataclass
class TrainConfig:
    """One training run. Defaults are the paper's (Oh & Cavallaro, V.A-V.B; A3C's reference for the agent)
    except the budget and worker count, which fit a laptop (the paper trains 20M steps with 16 workers), the
    curiosity module's learning rate, which a budget that small needs higher, and the reward remedies that
    measured best here (docs/results.md: the paper's reward taught the agent to turn in place):
    ``normalize_features="reward"``, ``normalize_reward="action"`` with eta 0.01, ``episodic_novelty="frame"``,
    ``timeout_as_terminal=True`` and ``adam_eps=1e-8``. :data:`PRESETS` ``"paper"`` restores the paper's values.
    These field defaults are the ``base`` preset; ``train`` starts a new RecurrentA2C run from ``search`` over
    them (:meth:`from_preset`), the learner that reached a sparse goal most often here.

    :param method: ``"ar4e"``, ``"icm"`` or ``"none"`` (no curiosity: the paper's A3C row)
    :param setting: MyWayHome reward setting, ``"dense"``, ``"sparse"`` or ``"very_sparse"``
    :param task: ``"mywayhome"`` or ``"maze"`` (the maze ignores ``setting``; its ``size`` and ``maze_seed``
        go in ``env_kwargs``)
    :param algo: ``"recurrent_a2c"`` (the paper's A3C, run synchronously), ``"a2c"``, ``"ppo"`` or
        ``"recurrent_ppo"``
    :param total_timesteps: env steps over all envs (paper: 20M)
    :param n_envs: envs stepped together (paper: 16 asynchronous workers)
    :param seed: seed of the networks, the action sampling and the envs
    :param device: torch device of the policy and the curiosity module ("auto": CUDA when available)
    :param losses: AR4E's Table III row: ``"L_F+L_I"`` (full AR4E), ``"L_F1+L_I"``, ``"L_F2+L_I"``, ``"L_F"``,
        ``"L_I"``
    :param intrinsic_only: reward the agent with r_i only (Table II's self-supervised pre-training)
    :param init_from: a run directory or checkpoint to start the policy and curiosity module from (Table II's
        fine-tuning)
    :param eta: intrinsic reward scale; None: with ``normalize_reward`` :data:`NORMALIZED_ETA` (0.01, the mean
        r_i per step), else the method's paper value (AR4E 10, or 1 with ``init_from``; ICM 0.01)
    :param beta: forward vs inverse loss weight; None: the method's value (AR4E 0.4, ICM 0.2)
    :param triplet_gamma: AR4E's gamma, the weight of the triplet loss L_F2 in L_F (paper: 1.0)
    :param margin: AR4E's triplet margin m (paper: 3e-5)
    :param curiosity_learning_rate: Adam learning rate of the curiosity module (paper: 1e-4, over about 1M
        updates in 20M steps). Default 1e-3: at 1e-4 and the ~2k updates of a 300k-step run ICM's inverse model
        stayed at chance and AR4E's r_i below 4e-3 per step (measured, docs/results.md)
    :param curiosity_epochs: passes of the module over each rollout
    :param curiosity_batch_size: transitions per module update; None: the whole rollout in one step
    :param normalize_features: L2-normalise phi and the prediction: True in the module's losses and reward,
        ``"reward"`` (default) in the reward only, False (paper) nowhere. Measured: unnormalised, ||phi||^2 grew
        40-fold in 600 updates and r_i with it; normalised in the losses too, phi collapsed (r_i 1e-7)
    :param feature_reduction: ``"sum"`` or ``"mean"`` of the squared feature error; None: the module's default
        (AR4E mean, ICM sum)
    :param normalize_reward: None (paper), ``"reward"``, ``"return"``, ``"action"`` (default) or ``"balanced"``:
        divide the error by the running std of r_i or of the discounted intrinsic return, or by the running mean
        error of the action taken, or even the actions out on a fixed scale; eta then scales the normalised
        reward. Measured: a turn's error is about 1.6-2x a forward move's, and only ``"action"`` stopped the agent
        turning more than 60% of the time
    :param center_reward: subtract the running mean of r_i, so it averages 0 (default False). A normalised
        r_i of eta per step is worth about eta / (1 - gamma) = 1 to an agent going on, as much as the armour: with
        it centred, reaching the goal forgoes nothing on average
    :param episodic_novelty: None (paper), ``"phi"`` or ``"frame"`` (default): multiply r_i by 1 / sqrt(visits
        of s_t+1's coarse code in the episode) (RIDE's episodic count). Measured: it makes the maze agent explore
        (1.39x a random agent's cells at 600k, 1.08x without), but on sparse MyWayHome it keeps the agent in its
        start room after 400k (a corridor's walls share few codes): 0.97-1.12x at 600k, 1.74-1.75x without;
        ``"position"``: the map cell of ``info["position"]``, an oracle place code (a diagnostic);
        ``"reachability"``: 1 - similarity of s_t+1 to an episodic memory of states, judged by a network that
        learns from the agent's episodes which frames lie within 5 steps of each other (Episodic Curiosity,
        Savinov et al. 2019): a learned place code
    :param novelty_after_normalization: apply the episodic factor to the normalised r_i (default False: to the
        module's error, before ``normalize_reward``). With ``"action"`` normalisation applied after it, each action's
        running mean takes in that action's usual factor and divides it back out, so a turn in a place already seen
        is paid about as much as a turn that finds a new one. Measured with reachability (docs/results.md, 2 seeds
        per task): no better on either task, and below a random agent's coverage on very sparse
    :param novelty_kwargs: further settings of the episodic factor's class (``EpisodicReachability`` for
        ``"reachability"``, e.g. ``{"updates": 4, "learning_rate": 1e-3}``; else ``EpisodicNovelty``); needs
        ``episodic_novelty``
    :param lifelong_novelty: True: also divide r_i by sqrt(visits of s_t+1's code over the whole run) (Tang et
        al.'s count bonus; with ``"reachability"``, of its landmark, a place the run has met:
        :class:`~sb3_ar4e.curiosity.landmarks.ReachabilityLandmarks`); ``"rnd"``: also multiply it by NGU's
        lifelong modulator, clip(1 + (e - mean e) / std e, 1, 5), e the error of a predictor of a fixed random
        network on s_t+1, which falls where the run has often been
        (:class:`~sb3_ar4e.curiosity.lifelong.RandomNetworkDistillation`); either needs ``episodic_novelty``
    :param total_reward_clip: clip r_e + r_i to [-c, c] (the ICM reference: 1); None does not clip
    :param success_fade: multiply r_i by ``max(0, 1 - s / success_fade)``, ``s`` the success share of the
        last 100 episodes: 1.0 fades curiosity linearly as the goal is found; None (default) does not fade
    :param share_features: the paper's agent (V.A): the policy reads phi(s_t) = f(s_t, no action) from AR4E's
        forward model, and the policy gradient trains it along with the module's losses; False gives the policy a
        universe-head CNN of its own, as ICM's reference does
    :param timeout_as_terminal: do not bootstrap the value at a timeout (default, the ICM reference's A3C);
        False bootstraps it as SB3 does
    :param curiosity_kwargs: further keyword arguments of the module class (e.g. ``reward_clip``)
    :param wrapper_kwargs: further keyword arguments of :class:`~sb3_ar4e.AR4ERewardWrapper` (e.g.
        ``episodic_novelty``, ``total_reward_clip``, ``truncation_as_terminal``)
    :param learning_rate: Adam learning rate of the policy (paper: 1e-4)
    :param n_steps: steps per env in a rollout, and the BPTT length (A3C: 20)
    :param gamma: discount factor (A3C: 0.99)
    :param gae_lambda: GAE lambda (A3C: 1.0, n-step returns)
    :param ent_coef: entropy coefficient (A3C: 0.01)
    :param vf_coef: value loss coefficient (A3C: 0.5)
    :param max_grad_norm: gradient norm clip (A3C: 40)
    :param adam_eps: epsilon of the policy's Adam (default 1e-8, TensorFlow's, which A3C's reference used);
        None: SB3's 1e-5, which is larger than the square root of the policy head's gradient moments here
        (measured: 2e-7) and so damped its updates about 50-fold
    :param lstm_hidden_size: LSTM units of the recurrent policies (paper: 256)
    :param sil_updates: self-imitation steps per rollout of ``RecurrentA2C`` (Oh et al., 2018: replay past steps
        whose return beat the value); 0, the paper's agent, is off. Needs ``algo="recurrent_a2c"``
    :param sil_reward: what self-imitation imitates: ``"total"`` (the SIL paper's), returns of r_e + r_i;
        ``"extrinsic"``, returns of r_e alone against a value head of r_e, so that only reaching the goal is
        replayed (with curiosity from scratch it is what learned dense MyWayHome, docs/results.md). Needs
        ``sil_updates > 0``
    :param sil_timeout_bootstrap: whether self-imitation's returns of a timed-out episode take the value's bootstrap
        (True, SB3's way); False stops them at the time limit, so that with no living reward a failed episode
        returns exactly 0. Needs ``sil_updates > 0``
    :param sil_replay: ``"beating"``: self-imitation keeps every sequence, and drops one from the replay once the
        value caught up with it; ``"rewarded"`` (the SIL paper's code): only sequences with a reward ahead, never
        dropped (priority floor 1e-6). Needs ``sil_timeout_bootstrap=False``
    :param extrinsic_gamma: discount of r_e's own returns where r_e has a value head of its own (``sil_reward=
        "extrinsic"`` or ``intrinsic_returns="continuing"``), as RND's 0.999 for r_e against 0.99 for r_i; None
        (default): ``gamma``. At 0.99 a goal 400 steps away returns 0.018 at the start, so self-imitation of a
        late find imitates little but its last 100 steps
    :param intrinsic_returns: ``"episodic"`` (A3C's): r_i's return stops at an episode end, so ending at the goal
        also ends the curiosity reward; ``"continuing"``: it runs on into the next episode, with a value head of
        r_e beside the critic's of r_i (RND's non-episodic returns). Needs curiosity and ``RecurrentA2C``
    :param algo_kwargs: further keyword arguments of the algorithm class (e.g. PPO's ``n_epochs``)
    :param env_kwargs: keyword arguments of ``MyWayHomeEnv`` (defaults: action repeat 4, 2100-tic episodes)
    :param frame_stack: observations are the last this many frames, as channels (SB3's ``VecFrameStack``), for
        the policy and the curiosity module alike; the ICM reference's A3C sees 4. Default 1, the frame alone
    :param checkpoint_freq: env steps between checkpoints (one is also written at the end and on Ctrl-C)
    :param keep_checkpoints: checkpoints kept on disk, newest first
    :param position_interval: record every env's position every this many vec-env steps (exploration map)
    :param stats_window: episodes in the recent success ratio and return of progress and reports
    :param log_interval: rollouts between two TensorBoard writes
    :param torch_threads: torch CPU threads (1: ViZDoom's engine processes need the other cores)
    :param vec_env: ``"dummy"`` (SB3's DummyVecEnv, one env after another) or ``"threaded"``
        (:class:`~sb3_ar4e.ThreadedVecEnv`, every engine at once); the same steps either way
    :param curiosity_in_background: train the module on each rollout in a second thread while the policy
        updates and the next rollout is collected (:class:`~sb3_ar4e.AR4ECallback`'s ``train_in_background``);
        the rollout's rewards are then paid at its end, the same as in step. None (default): on, except with
        ``share_features`` (the policy's update writes the same forward model). Measured: 1.32x the steps/s of
        training in step on an idle machine, 1.04x with another run on the cores
    :param logdir: parent folder of run directories
    """

    method: str = "ar4e"
    setting: str = "dense"
    task: str = "mywayhome"
    algo: str = "recurrent_a2c"
    total_timesteps: int = 20_000
    n_envs: int = 8
    seed: int = 0
    device: str = "auto"
    losses: str = DEFAULT_LOSSES
    intrinsic_only: bool = False
    init_from: str | None = None
    eta: float | None = None
    beta: float | None = None
    triplet_gamma: float = 1.0
    margin: float = 3e-5
    curiosity_learning_rate: float = 1e-3
    curiosity_epochs: int = 1
    curiosity_batch_size: int | None = None
    normalize_features: bool | str = "reward"
    feature_reduction: str | None = None
    normalize_reward: str | None = "action"
    center_reward: bool = False
    episodic_novelty: str | None = "frame"
    novelty_after_normalization: bool = False
    novelty_kwargs: dict[str, Any] = field(default_factory=dict)
    lifelong_novelty: bool | str = False
    total_reward_clip: float | None = None
    success_fade: float | None = None
    share_features: bool = False
    timeout_as_terminal: bool = True
    curiosity_kwargs: dict[str, Any] = field(default_factory=dict)
    wrapper_kwargs: dict[str, Any] = field(default_factory=dict)
    learning_rate: float = 1e-4
    n_steps: int = 20
    gamma: float = 0.99
    gae_lambda: float = 1.0
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 40.0
    adam_eps: float | None = 1e-8
    lstm_hidden_size: int = 256
    sil_updates: int = 0
    sil_reward: str = "total"
    sil_timeout_bootstrap: bool = True
    sil_replay: str = "beating"
    extrinsic_gamma: float | None = None
    intrinsic_returns: str = "episodic"
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    frame_stack: int = 1
    checkpoint_freq: int = 10_000
    keep_checkpoints: int = 3
    position_interval: int = 4
    stats_window: int = 100
    log_interval: int = 10
    torch_threads: int = 1
    vec_env: str = "dummy"
    curiosity_in_background: bool | None = None
    logdir: str = "runs"

    def __post_init__(self) -> None:
        check_field_types(self)
        self.method = canonical_choice(self.method, METHODS, "method")
        self.algo = canonical_choice(self.algo, ALGORITHMS, "algorithm")
        self.task = canonical_choice(self.task, TASKS, "task")
        self.setting = normalize_setting(self.setting)
        self.losses = canonical_loss_row(self.losses)
        check_config(self)
        # JSON-normal dicts (tuples become lists), so a config read back from config.json compares equal
        for name in ("curiosity_kwargs", "wrapper_kwargs", "novelty_kwargs", "algo_kwargs", "env_kwargs"):
            setattr(self, name, json.loads(json.dumps(getattr(self, name))))

    @property
    def curiosity(self) -> bool:
        """Whether the run trains a curiosity module."""
        return self.method != "none"

    @property
    def trains_curiosity_in_background(self) -> bool:
        """Whether the module trains in a second thread: ``curiosity_in_background``, or when None, unless the
        policy shares the module's forward model."""
        if self.curiosity_in_background is None:
            return not self.share_features
        return self.curiosity_in_background

    def resolved(self) -> TrainConfig:
        """A copy with ``eta`` and ``beta`` filled in: the method's paper values, or :data:`NORMALIZED_ETA` for
        a normalised reward.

        :return: the copy (this config is unchanged)
        """
        if not self.curiosity:
            return dataclasses.replace(self)
        defaults = METHOD_DEFAULTS[self.method]
        if self.eta is not None:
            eta = self.eta
        elif self.normalize_reward:
            eta = NORMALIZED_ETA / (10.0 if self.init_from else 1.0)
        else:
            eta = defaults["eta_finetune" if self.init_from else "eta"]
        beta = self.beta if self.beta is not None else defaults["beta"]
        return dataclasses.replace(self, eta=float(eta), beta=float(beta))

    def run_name(self) -> str:
        """The default run directory name, e.g. ``ar4e-dense-s0`` or ``ar4e-L_F1+L_I-sparse-s1``.

        :return: method, non-default variants, setting and seed joined by dashes
        """
        parts = [self.method]
        if self.algo != "recurrent_a2c":
            parts.append(self.algo)
        if self.losses != DEFAULT_LOSSES:
            parts.append(self.losses)
        if self.intrinsic_only:
            parts.append("intrinsic")
        if self.init_from:
            parts.append("finetune")
        return "-".join([*parts, self.setting if self.task == "mywayhome" else self.task, f"s{self.seed}"])

    def label(self, hyperparameters: Iterable[str] | None = None) -> str:
        """The name of this run's method in plots, e.g. ``AR4E``, ``ICM``, ``A2C without curiosity``, followed by
        the preset it holds (:meth:`nearest_preset`, unless ``base``) and the hyper-parameters it changes from
        that preset's values: ``AR4E (eta=1)``, ``AR4E (search)``, ``AR4E (search, eta=0.05)``.

        :param hyperparameters: name only these of the changed hyper-parameters (None: all of them);
            :func:`~sb3_ar4e.experiments.labels.distinguishing_labels` passes the ones that differ among the runs
            compared
        :return: a label shared by the runs that differ only in seed
        """
        return run_label(self, hyperparameters)

    def changed_hyperparameters(self, preset: str = "base") -> dict[str, Any]:
        """The learning settings this run sets away from a preset's values for its method (so runs that differ
        in them are never averaged as seeds of one curve).

        :param preset: a name in :data:`~sb3_ar4e.experiments.presets.PRESETS`; ``base``: the field defaults
        :return: field name -> this run's value, for fields other than the method, setting, algorithm, seed,
            budget, the variants :meth:`label` already names and bookkeeping
        """
        this, reference = self.resolved(), self.preset_reference(preset)
        skip = set(LABELLED_FIELDS) | RESUMABLE_FIELDS
        if not self.curiosity:
            skip |= CURIOSITY_FIELDS
        names = [f.name for f in dataclasses.fields(self) if f.name not in skip]
        return {name: getattr(this, name) for name in names if getattr(this, name) != getattr(reference, name)}

    def preset_reference(self, preset: str = "base") -> TrainConfig:
        """The config :meth:`changed_hyperparameters` compares this run with: a preset's values for this run's
        method, resolved.

        :param preset: a name in :data:`~sb3_ar4e.experiments.presets.PRESETS`; ``base``: the field defaults
        :return: the preset's config, with a field tied to one this run changes as ``train`` would have built it
        """
        given = {"method": self.method, "init_from": self.init_from}
        reference = TrainConfig.from_preset(preset, **given)
        # a preset's field tied to another this run changes is the one `train` would have built (none of it)
        leaders = {field: getattr(self, field) for field in TIED_FIELDS.values()}
        tied = TrainConfig.from_preset(preset, **given, **leaders)
        return dataclasses.replace(reference, **{name: getattr(tied, name) for name in TIED_FIELDS}).resolved()

    def nearest_preset(self) -> str:
        """The preset whose values this run changes the fewest of, which its label names: a run saved before
        the presets existed, or built field by field, is named by what it holds, not by how it was made.

        :return: a name in :data:`~sb3_ar4e.experiments.presets.PRESETS`; ``base`` (the field defaults) on a tie
        """
        names = sorted(PRESETS, key=lambda name: name != "base")  # base first: min() keeps a tie's first
        return min(names, key=lambda name: len(self.changed_hyperparameters(name)))

    def to_dict(self) -> dict[str, Any]:
        """:return: the fields as a JSON-ready dict"""
        return dataclasses.asdict(self)

    @classmethod
    def from_preset(cls, preset: str | None = None, **fields: Any) -> TrainConfig:
        """A config of ``fields`` over a preset's values, as ``train`` builds a new run's: ``TrainConfig(...)``
        itself holds the field defaults (the ``base`` preset).

        :param preset: a name in :data:`~sb3_ar4e.experiments.presets.PRESETS`; None:
            :func:`~sb3_ar4e.experiments.presets.default_preset` of the run's algorithm (``search`` for RecurrentA2C)
        :param fields: TrainConfig fields; a dict field adds its keys to the preset's
        :raises ValueError: on an unknown preset or a bad value
        """
        name = preset if preset is not None else default_preset(fields.get("algo", cls.algo))
        return cls.from_dict(with_preset(name, fields))

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> TrainConfig:
        """Rebuild a config; fields missing from ``values`` take their defaults.

        :param values: a dict from :meth:`to_dict`
        :raises ValueError: naming any key that is not a field
        """
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        if unknown:
            raise ValueError(f"unknown TrainConfig field(s): {', '.join(unknown)}")
        return cls(**values)

    @classmethod
    def from_saved(cls, values: dict[str, Any]) -> TrainConfig:
        """Rebuild a saved config (a run's ``config.json``, a checkpoint's or a study's): a field it lacks
        because the run predates the field takes the value that reproduces how that run was trained
        (:data:`ADDED_FIELDS`), not today's default.

        :param values: a dict from :meth:`to_dict`, of this or an older version
        :raises ValueError: naming any key that is not a field
        """
        return cls.from_dict({**{k: v for k, v in ADDED_FIELDS.items() if k not in values}, **values})

    def to_json(self) -> str:
        """:return: the config as indented JSON"""
        return json.dumps(self.to_dict(), indent=2, sort_keys=False) + "\n"

    def differences(self, other: TrainConfig, ignore: frozenset[str] = frozenset()) -> dict[str, tuple[Any, Any]]:
        """Fields whose values differ between this config and ``other``.

        :param other: the config to compare with
        :param ignore: field names left out of the comparison
        :return: field -> (this value, other value)
        """
        mine, theirs = self.to_dict(), other.to_dict()
        return {name: (mine[name], theirs[name]) for name in mine if name not in ignore and mine[name] != theirs[name]}

    def check_resumable(self, requested: TrainConfig, run_dir: str | Path) -> None:
        """Raise unless ``requested`` differs from this (the run's) config only in :data:`RESUMABLE_FIELDS`.

        :param requested: the config a resume asks for
        :param run_dir: the run, named in the error
        :raises ConfigMismatchError: listing every differing field
        """
        differences = self.resolved().differences(requested.resolved(), ignore=RESUMABLE_FIELDS)
        if differences:
            raise ConfigMismatchError(differences, run_dir)
