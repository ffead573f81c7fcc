"""RecurrentA2C: synchronous A2C with an LSTM policy, the stand-in for the paper's A3C agent."""

from __future__ import annotations

import os
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from sb3_contrib.common.recurrent.type_aliases import RNNStates
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import explained_variance, obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv
from torch.nn import functional as F

from sb3_ar4e.recurrent_a2c.buffers import RecurrentSequenceRolloutBuffer
from sb3_ar4e.recurrent_a2c.extrinsic_value import (
    ExtrinsicValueFit,
    add_extrinsic_value_head,
    extrinsic_targets,
    extrinsic_value_head,
)
from sb3_ar4e.recurrent_a2c.policies import CnnLstmPolicy, MlpLstmPolicy
from sb3_ar4e.recurrent_a2c.rollout_rewards import RolloutRewards
from sb3_ar4e.recurrent_a2c.self_imitation import SelfImitationBuffer
from sb3_ar4e.recurrent_a2c.self_imitation_update import self_imitation_step
from sb3_ar4e.recurrent_a2c.validation import (
    check_arguments,
    check_batch_size,
    check_extrinsic_gamma,
    check_intrinsic_returns,
    check_self_imitation,
    check_spaces,
    has_extrinsic_value_head,
)

SelfRecurrentA2C = TypeVar("SelfRecurrentA2C", bound="RecurrentA2C")


class RecurrentA2C(OnPolicyAlgorithm):
    """Advantage Actor-Critic with a recurrent (LSTM) policy: A2C's update (one gradient step on the
    whole rollout, no ratio clipping, no epochs) on ``n_envs`` sequences of ``n_steps`` steps.

    ``batch_size=n_steps`` takes A3C's update rate instead: one gradient step per env's sequence, one after
    another, as each A3C worker steps the shared weights on its own rollout (one update per ``n_steps`` env
    steps, ``n_envs`` times A2C's). The later sequences' gradients are then taken at weights that moved
    since their actions were sampled, as A3C applies a worker's gradient to weights that other workers moved.

    The LSTM state is carried from one rollout to the next and reset where an episode starts; each
    update back-propagates through the ``n_steps`` of its rollout (truncated BPTT, as A3C). The defaults
    are the A3C agent of the AR4E and ICM papers: Adam at 1e-4, 20-step rollouts, gamma 0.99, GAE lambda
    1.0 (n-step returns), entropy 0.01, value coefficient 0.5, gradient norm clipped at 40. A3C sums the
    losses over a rollout where SB3 averages them; Adam is insensitive to that scale, the clip is not.

    ``sil_updates > 0`` adds self-imitation (Oh et al., 2018; :mod:`~sb3_ar4e.recurrent_a2c.self_imitation`):
    after each A2C step, ``sil_updates`` more gradient steps replay past sequences whose Monte-Carlo return
    beat the value, so that a rare success is learned from more than once. Its buffer is not in the model's
    ``save`` (as SB3's replay buffers): :meth:`save_self_imitation_buffer` and
    :meth:`load_self_imitation_buffer` keep it, else a loaded model starts with an empty one.
    ``sil_reward="extrinsic"`` takes the returns of the env's own reward (``info["extrinsic_reward"]``, which
    :class:`~sb3_ar4e.AR4ERewardWrapper` writes) instead of the reward the policy trains on, so that the
    surprises of a curiosity reward are not imitated, and compares them with a value head of r_e alone on the
    critic's latent (:mod:`~sb3_ar4e.recurrent_a2c.extrinsic_value`), trained with the policy on n-step returns of r_e.
    ``sil_learning_starts`` holds the replay back until that many env steps (the buffer fills from the
    start, as SB3's ``learning_starts``), so that a curious agent learns to leave its start before its own
    best returns are amplified. ``intrinsic_returns="continuing"`` lets the return of r_i run on across
    episode ends (RND's non-episodic returns, :mod:`~sb3_ar4e.recurrent_a2c.intrinsic_returns`), so that ending
    an episode at the goal does not also end the curiosity reward the value counted on: the critic then values
    r_i alone, the extrinsic value head r_e, and the policy follows the sum of their advantages.

    :param policy: "CnnLstmPolicy", "MlpLstmPolicy" or a ``RecurrentActorCriticPolicy`` subclass
    :param env: the environment to learn from (if registered in Gym, can be str)
    :param learning_rate: learning rate, or a function of the remaining progress (1 to 0)
    :param n_steps: steps per env in a rollout, and the BPTT length
    :param gamma: discount factor
    :param gae_lambda: GAE lambda (1.0: n-step returns bootstrapped at the end of the rollout)
    :param ent_coef: entropy coefficient
    :param vf_coef: value loss coefficient
    :param max_grad_norm: the gradient norm is clipped to this value
    :param normalize_advantage: normalise advantages per batch (not in A2C/A3C)
    :param batch_size: samples per gradient step, whole env sequences: None (default, A2C) for the whole
        rollout, ``n_steps`` for one env's rollout per step (A3C's update rate), or a multiple in between
    :param sil_updates: self-imitation gradient steps per rollout (0: off; the SIL paper's A2C: 4)
    :param sil_batch_size: transitions replayed per self-imitation step, whole sequences; None: twice the
        rollout (320 with 8 envs x 20 steps, as measured here; SIL: 512)
    :param sil_buffer_size: transitions the self-imitation buffer keeps (SIL: 1e5)
    :param sil_value_coef: weight of the self-imitation value loss (SIL: 0.01)
    :param sil_alpha: priority exponent of the replay (SIL: 0.6)
    :param sil_beta: importance-weight exponent of the replay (SIL: 0.1)
    :param sil_reward: ``"total"`` (default, the SIL paper's): returns of the reward the policy trains on;
        ``"extrinsic"``: of ``info["extrinsic_reward"]`` where the infos have it (else the reward itself),
        compared with a value head of that reward alone
    :param sil_learning_starts: env steps (``num_timesteps``) before the first self-imitation step; 0 (the
        SIL paper's): from the first rollout
    :param sil_timeout_bootstrap: whether self-imitation's returns of an episode cut by a time limit take the
        value's bootstrap there, gamma * V(s_T) (True, default), or stop at the cut (False: a timed-out episode
        returns what it collected). With a goal reward and no living reward, False makes a failed episode's
        return exactly 0, so that only reaching the goal is imitated, not the value's own estimate
    :param sil_replay: which sequences self-imitation keeps: ``"beating"`` (default) all, drawn by how far their
        return beat the value, a sequence the value caught up with is not drawn again; ``"rewarded"`` (the SIL
        paper's code) only those with a positive reward ahead, with a priority floor of 1e-6, so that a success
        stays in the replay after the value caught up with it. Needs ``sil_timeout_bootstrap=False``
    :param extrinsic_gamma: discount of r_e's own returns, where r_e has a value head of its own (with
        ``sil_reward="extrinsic"`` or ``intrinsic_returns="continuing"``): the head's targets, its bootstrap at
        timeouts and self-imitation's returns. None (default): ``gamma``. RND discounts r_e at 0.999 and r_i at
        0.99: at 0.99 a goal 400 steps away is worth 0.99^400 = 0.018 at the start
    :param intrinsic_returns: ``"episodic"`` (default, A3C's): one critic of r_e + r_i, cut at episode ends;
        ``"continuing"``: the critic's return of r_i runs across episode ends and a value head of r_e is cut
        there (r_e from ``info["extrinsic_reward"]``; with self-imitation, needs ``sil_reward="extrinsic"``)
    :param use_sde: use generalised State Dependent Exploration (Box actions)
    :param sde_sample_freq: sample a new gSDE noise matrix every n steps (-1: once per rollout)
    :param rollout_buffer_class: a :class:`RecurrentSequenceRolloutBuffer` subclass (None: that class)
    :param rollout_buffer_kwargs: keyword arguments of the rollout buffer
    :param stats_window_size: episodes averaged in the rollout logs
    :param tensorboard_log: tensorboard log folder (None: no tensorboard)
    :param policy_kwargs: keyword arguments of the policy (e.g. ``lstm_hidden_size``)
    :param verbose: 0 no output, 1 info, 2 debug
    :param seed: seed of the pseudo-random generators
    :param device: torch device ("auto": GPU if available)
    :param _init_setup_model: build the networks at creation
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "CnnLstmPolicy": CnnLstmPolicy,
        "MlpLstmPolicy": MlpLstmPolicy,
    }
    policy: RecurrentActorCriticPolicy
    rollout_buffer: RecurrentSequenceRolloutBuffer

    def __init__(
        self,
        policy: str | type[RecurrentActorCriticPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-4,
        n_steps: int = 20,
        gamma: float = 0.99,
        gae_lambda: float = 1.0,
        ent_coef: float = 0.01,
        vf_coef: float = 0.5,
        max_grad_norm: float = 40.0,
        normalize_advantage: bool = False,
        batch_size: int | None = None,
        sil_updates: int = 0,
        sil_batch_size: int | None = None,
        sil_buffer_size: int = 100_000,
        sil_value_coef: float = 0.01,
        sil_alpha: float = 0.6,
        sil_beta: float = 0.1,
        sil_reward: str = "total",
        sil_learning_starts: int = 0,
        sil_timeout_bootstrap: bool = True,
        sil_replay: str = "beating",
        extrinsic_gamma: float | None = None,
        intrinsic_returns: str = "episodic",
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        rollout_buffer_class: type[RecurrentSequenceRolloutBuffer] | None = None,
        rollout_buffer_kwargs: dict[str, Any] | None = None,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        rollout_buffer_class = rollout_buffer_class or RecurrentSequenceRolloutBuffer
        check_arguments(policy, self.policy_aliases, n_steps, rollout_buffer_class)
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            n_steps=n_steps,
            gamma=gamma,
            gae_lambda=gae_lambda,
            ent_coef=ent_coef,
            vf_coef=vf_coef,
            max_grad_norm=max_grad_norm,
            use_sde=use_sde,
            sde_sample_freq=sde_sample_freq,
            rollout_buffer_class=rollout_buffer_class,
            rollout_buffer_kwargs=rollout_buffer_kwargs,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
            # checked by check_spaces with a ValueError rather than SB3's assert
            supported_action_spaces=None,
        )
        if self.env is not None:
            check_spaces(self.observation_space, self.action_space)
        self.normalize_advantage = normalize_advantage
        self.batch_size = batch_size
        self.sil_updates, self.sil_batch_size, self.sil_buffer_size = sil_updates, sil_batch_size, sil_buffer_size
        self.sil_value_coef, self.sil_alpha, self.sil_beta = sil_value_coef, sil_alpha, sil_beta
        self.sil_reward, self.sil_learning_starts = sil_reward, sil_learning_starts
        self.sil_timeout_bootstrap, self.sil_replay = sil_timeout_bootstrap, sil_replay
        self.intrinsic_returns, self.extrinsic_gamma = intrinsic_returns, extrinsic_gamma
        self.self_imitation: SelfImitationBuffer | None = None
        self._last_lstm_states: RNNStates | None = None
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        check_batch_size(self.batch_size, self.n_steps, self.n_envs)
        if self.sil_batch_size is None:
            self.sil_batch_size = 2 * self.n_steps * self.n_envs
        check_self_imitation(
            self.sil_updates,
            self.sil_batch_size,
            self.sil_buffer_size,
            self.n_steps,
            self.sil_reward,
            self.sil_learning_starts,
            self.sil_timeout_bootstrap,
            self.sil_replay,
        )
        check_intrinsic_returns(self.intrinsic_returns, self.sil_updates, self.sil_reward)
        has_extrinsic_head = has_extrinsic_value_head(self.sil_updates, self.sil_reward, self.intrinsic_returns)
        check_extrinsic_gamma(self.extrinsic_gamma, has_extrinsic_head)
        if self.intrinsic_returns == "continuing":
            # in the buffer, so that a callback recomputing the returns (AR4ECallback's deferred r_i) keeps them
            self.rollout_buffer_kwargs = {**self.rollout_buffer_kwargs, "continuing_returns": True}
        super()._setup_model()
        lstm = self.policy.lstm_actor
        state_shape = (lstm.num_layers, self.n_envs, lstm.hidden_size)
        pi_states = (th.zeros(state_shape, device=self.device), th.zeros(state_shape, device=self.device))
        # a separate critic LSTM (sb3-contrib's policies) has its own states; a shared one reuses pi's
        vf_states = pi_states
        if self.policy.lstm_critic is not None:
            vf_states = tuple(th.zeros_like(state) for state in pi_states)
        self._last_lstm_states = RNNStates(pi_states, vf_states)
        if self.sil_updates > 0:
            self.self_imitation = SelfImitationBuffer(
                self.sil_buffer_size,
                self.n_steps,
                self.n_envs,
                self.observation_space,
                self.rollout_buffer.action_dim,
                (lstm.num_layers, lstm.hidden_size),
                gamma=self._extrinsic_gamma if self.sil_reward == "extrinsic" else self.gamma,
                alpha=self.sil_alpha,
                beta=self.sil_beta,
                seed=self.seed,
                replay=self.sil_replay,
            )
        self._rollout_rewards = RolloutRewards(
            self.n_steps,
            self.n_envs,
            extrinsic=has_extrinsic_head,
            continuing=self.intrinsic_returns == "continuing",
            sil_reward=self.sil_reward if self.sil_updates > 0 else None,
            sil_timeout_bootstrap=self.sil_timeout_bootstrap,
        )
        if has_extrinsic_head:
            add_extrinsic_value_head(self.policy, self.lr_schedule(1))

    @property
    def _extrinsic_rewards(self) -> np.ndarray | None:
        """r_e of the last rollout, bootstrapped with its own head at truncations; None without that head."""
        return self._rollout_rewards.extrinsic

    @property
    def _extrinsic_gamma(self) -> float:
        """The discount of r_e's own returns: ``extrinsic_gamma``, or ``gamma`` where it is None."""
        return self.gamma if self.extrinsic_gamma is None else self.extrinsic_gamma

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RecurrentSequenceRolloutBuffer,  # type: ignore[override]
        n_rollout_steps: int,
    ) -> bool:
        """Collect ``n_rollout_steps`` steps per env with the current policy, carrying the LSTM state.

        :param env: the training environment
        :param callback: called at every step and at the start and end of the rollout
        :param rollout_buffer: the buffer to fill
        :param n_rollout_steps: steps per env
        :return: False if the callback stopped training early
        """
        assert self._last_obs is not None and self._last_lstm_states is not None
        self.policy.set_training_mode(False)
        n_steps = 0
        rollout_buffer.reset()
        if self.use_sde:
            self.policy.reset_noise(env.num_envs)
        callback.on_rollout_start()

        lstm_states = self._last_lstm_states
        while n_steps < n_rollout_steps:
            if self.use_sde and self.sde_sample_freq > 0 and n_steps % self.sde_sample_freq == 0:
                self.policy.reset_noise(env.num_envs)

            with th.no_grad():
                obs_tensor = obs_as_tensor(self._last_obs, self.device)  # type: ignore[arg-type]
                episode_starts = th.tensor(self._last_episode_starts, dtype=th.float32, device=self.device)
                actions, values, log_probs, lstm_states = self.policy(obs_tensor, lstm_states, episode_starts)
            actions = actions.cpu().numpy()

            clipped_actions = actions
            if isinstance(self.action_space, spaces.Box):
                if self.policy.squash_output:
                    clipped_actions = self.policy.unscale_action(clipped_actions)
                else:
                    clipped_actions = np.clip(actions, self.action_space.low, self.action_space.high)

            new_obs, rewards, dones, infos = env.step(clipped_actions)
            self.num_timesteps += env.num_envs

            callback.update_locals(locals())
            if not callback.on_step():
                return False

            self._update_info_buffer(infos, dones)
            n_steps += 1

            if isinstance(self.action_space, spaces.Discrete):
                actions = actions.reshape(-1, 1)

            rewards = self._rollout_rewards.add(
                n_steps - 1, self.policy, rewards, dones, infos, lstm_states, self.gamma, self._extrinsic_gamma
            )

            rollout_buffer.add(
                self._last_obs,  # type: ignore[arg-type]
                actions,
                rewards,
                self._last_episode_starts,  # type: ignore[arg-type]
                values,
                log_probs,
                lstm_states=self._last_lstm_states,
            )
            self._last_obs = new_obs  # type: ignore[assignment]
            self._last_episode_starts = dones
            self._last_lstm_states = lstm_states

        with th.no_grad():
            episode_starts = th.tensor(dones, dtype=th.float32, device=self.device)
            values = self.policy.predict_values(
                obs_as_tensor(new_obs, self.device),  # type: ignore[arg-type]
                lstm_states.vf,  # type: ignore[arg-type]
                episode_starts,
            )
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)

        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def train(self) -> None:
        """One gradient step per batch of the rollout (by default the whole of it), each batch replayed as
        its envs' sequences from the LSTM states the rollout started with.
        """
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)

        totals = {"policy_loss": 0.0, "value_loss": 0.0, "entropy_loss": 0.0, "loss": 0.0, "grad_norm": 0.0}
        head, extrinsic_fit = extrinsic_value_head(self.policy), None
        if head is not None:
            assert self._extrinsic_rewards is not None and self._last_lstm_states is not None
            totals["extrinsic_value_loss"] = 0.0
            targets = extrinsic_targets(
                self.policy,
                head,
                self._extrinsic_rewards,
                self.rollout_buffer.episode_starts,
                self._last_obs,  # type: ignore[arg-type]
                self._last_lstm_states,
                self._last_episode_starts,  # type: ignore[arg-type]
                self._extrinsic_gamma,
            )
            extrinsic_fit = ExtrinsicValueFit(head, targets)
        n_batches = 0
        for rollout_data in self.rollout_buffer.get(self.batch_size):
            actions = rollout_data.actions
            if isinstance(self.action_space, spaces.Discrete):
                actions = actions.long().flatten()

            extrinsic_value_loss = th.zeros((), device=self.device)
            if extrinsic_fit is None:
                values, log_prob, entropy = self.policy.evaluate_actions(
                    rollout_data.observations, actions, rollout_data.lstm_states, rollout_data.episode_starts
                )
            else:
                values, log_prob, entropy, latent_vf = self.policy.evaluate_sequences(  # type: ignore[operator]
                    rollout_data.observations, actions, rollout_data.lstm_states, rollout_data.episode_starts
                )
                extrinsic_value_loss = extrinsic_fit.batch_loss(latent_vf)
            values = values.flatten()

            advantages = rollout_data.advantages
            if self.intrinsic_returns == "continuing":
                assert extrinsic_fit is not None
                advantages = advantages + extrinsic_fit.last_batch_advantages()
            if self.normalize_advantage:
                advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)

            policy_loss = -(advantages * log_prob).mean()
            # value loss against the TD(gae_lambda) returns
            value_loss = F.mse_loss(rollout_data.returns, values)
            # without a closed-form entropy, -log_prob estimates it
            entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
            loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * (value_loss + extrinsic_value_loss)

            self.policy.optimizer.zero_grad()
            loss.backward()
            grad_norm = th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()
            self._n_updates += 1
            n_batches += 1
            parts = (policy_loss, value_loss, entropy_loss, loss, grad_norm, extrinsic_value_loss)
            for name, value in zip(totals, parts, strict=False):  # totals has no extrinsic entry without a head
                totals[name] += value.item()

        if self.self_imitation is not None:
            self.self_imitation.add_rollout(
                self.rollout_buffer,
                self._last_episode_starts,  # type: ignore[arg-type]
                rewards=self._rollout_rewards.self_imitation_rewards(self.rollout_buffer.rewards),
                values=None if extrinsic_fit is None else extrinsic_fit.rollout_values(self.n_envs),
            )
            if self.num_timesteps >= self.sil_learning_starts:
                for _ in range(self.sil_updates):
                    self._train_self_imitation()

        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/explained_variance", explained_var)
        # the mean over the rollout's batches (one batch by default)
        for name, total in totals.items():
            self.logger.record(f"train/{name}", total / n_batches)
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())

    def _train_self_imitation(self) -> None:
        """One self-imitation step on sequences drawn by priority; none until a stored step beat its value."""
        assert self.self_imitation is not None
        logged = self_imitation_step(
            self.policy,
            self.self_imitation,
            self.sil_batch_size // self.n_steps,  # type: ignore[operator]
            self.sil_value_coef,
            self.max_grad_norm,
            value_head=extrinsic_value_head(self.policy),
        )
        for name, value in (logged or {}).items():
            self.logger.record(f"train/{name}", value)

    def learn(
        self: SelfRecurrentA2C,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 100,
        tb_log_name: str = "RecurrentA2C",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfRecurrentA2C:
        """Train for ``total_timesteps`` env steps.

        :param total_timesteps: env steps to train for (summed over envs)
        :param callback: callback(s) called at every step
        :param log_interval: rollouts between two log dumps
        :param tb_log_name: name of the tensorboard run
        :param reset_num_timesteps: restart the step count (and the envs) instead of continuing
        :param progress_bar: show a progress bar (needs tqdm and rich)
        :return: the trained model
        """
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    def save_self_imitation_buffer(self, path: str | os.PathLike) -> None:
        """Save the self-imitation buffer's stored sequences (SB3's ``save_replay_buffer`` for this buffer).

        :param path: an ``.npz`` file (numpy adds the suffix to a name without it)
        :raises ValueError: if the model has no self-imitation (``sil_updates=0``)
        """
        self._require_self_imitation().save(path)

    def load_self_imitation_buffer(self, path: str | os.PathLike) -> None:
        """Load what :meth:`save_self_imitation_buffer` wrote into this model's buffer.

        :param path: the ``.npz`` file
        :raises ValueError: if the model has no self-imitation, or the file is of another buffer
        """
        self._require_self_imitation().load(path)

    def _require_self_imitation(self) -> SelfImitationBuffer:
        if self.self_imitation is None:
            raise ValueError("this RecurrentA2C has no self-imitation buffer (sil_updates=0); set sil_updates > 0")
        return self.self_imitation

    def _excluded_save_params(self) -> list[str]:
        # tensors, not pickled: a loaded model starts from zero LSTM states (_setup_model), as RecurrentPPO
        return [
            *super()._excluded_save_params(),
            "_last_lstm_states",
            "self_imitation",
            "_rollout_rewards",
        ]
