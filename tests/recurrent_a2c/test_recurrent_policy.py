"""The shared-LSTM policies: paper defaults, one LSTM trained by both heads, and the segmented sequence
evaluation against sb3-contrib's per-step loop."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticCnnPolicy, RecurrentActorCriticPolicy
from sb3_contrib.common.recurrent.type_aliases import RNNStates
from torch import nn

from sb3_ar4e import RecurrentA2C, UniverseHeadExtractor
from sb3_ar4e.recurrent_a2c import CnnLstmPolicy, MlpLstmPolicy


def constant_schedule(_: float) -> float:
    return 1e-4


@pytest.fixture
def image_policy() -> CnnLstmPolicy:
    return CnnLstmPolicy(spaces.Box(0, 255, (1, 42, 42), np.uint8), spaces.Discrete(4), constant_schedule)


def test_cnn_lstm_policy_is_the_papers_network(image_policy: CnnLstmPolicy) -> None:
    assert isinstance(image_policy, RecurrentActorCriticCnnPolicy)
    assert isinstance(image_policy.features_extractor, UniverseHeadExtractor)
    assert image_policy.features_dim == 288
    lstms = [module for module in image_policy.modules() if isinstance(module, nn.LSTM)]
    assert len(lstms) == 1 and lstms[0] is image_policy.lstm_actor
    assert (image_policy.lstm_actor.input_size, image_policy.lstm_actor.hidden_size) == (288, 256)
    assert image_policy.lstm_critic is None and image_policy.critic is None
    # linear heads straight on the LSTM output
    assert sum(p.numel() for p in image_policy.mlp_extractor.parameters()) == 0
    assert (image_policy.action_net.in_features, image_policy.action_net.out_features) == (256, 4)
    assert (image_policy.value_net.in_features, image_policy.value_net.out_features) == (256, 1)
    assert isinstance(image_policy.optimizer, th.optim.Adam)


def test_algorithm_defaults_are_the_papers() -> None:
    defaults = {name: p.default for name, p in inspect.signature(RecurrentA2C).parameters.items()}
    expected = dict(
        learning_rate=1e-4, n_steps=20, gamma=0.99, gae_lambda=1.0, ent_coef=0.01, vf_coef=0.5, max_grad_norm=40.0
    )
    assert {name: defaults[name] for name in expected} == expected
    policy_defaults = inspect.signature(CnnLstmPolicy).parameters
    assert policy_defaults["features_extractor_class"].default is UniverseHeadExtractor
    assert policy_defaults["lstm_hidden_size"].default == 256
    assert policy_defaults["optimizer_class"].default is th.optim.Adam
    assert RecurrentA2C.policy_aliases == {"CnnLstmPolicy": CnnLstmPolicy, "MlpLstmPolicy": MlpLstmPolicy}


def test_the_lstm_gets_gradients_from_the_actor_and_from_the_critic(image_policy: CnnLstmPolicy) -> None:
    obs = th.rand(6, 1, 42, 42)
    states = RNNStates(*[(th.zeros(1, 2, 256), th.zeros(1, 2, 256))] * 2)
    starts = th.tensor([1.0, 0, 0, 1, 0, 0])
    for head in ("critic", "actor"):
        image_policy.zero_grad()
        values, log_prob, _ = image_policy.evaluate_actions(obs, th.zeros(6, dtype=th.long), states, starts)
        (values.sum() if head == "critic" else log_prob.sum()).backward()
        for name, parameter in image_policy.lstm_actor.named_parameters():
            assert parameter.grad is not None and parameter.grad.abs().sum() > 0, f"{head} gave {name} no gradient"


def test_rollout_states_are_shared_by_actor_and_critic(image_policy: CnnLstmPolicy) -> None:
    zeros = (th.zeros(1, 3, 256), th.zeros(1, 3, 256))
    _, values, _, states = image_policy(th.rand(3, 1, 42, 42), RNNStates(zeros, zeros), th.ones(3))
    assert states.pi is states.vf
    assert values.shape == (3, 1)
    assert states.pi[0].abs().sum() > 0


@pytest.mark.parametrize(("seq_len", "start_probability"), [(13, 0.0), (13, 0.15), (13, 1.0), (1, 0.0), (1, 0.5)])
def test_segmented_sequences_equal_contribs_per_step_loop(seq_len: int, start_probability: float) -> None:
    generator = th.Generator().manual_seed(0)
    n_seq, n_features = 5, 7
    lstm = nn.LSTM(n_features, 6, num_layers=2)
    features = th.randn(n_seq * seq_len, n_features, generator=generator)
    states = (th.randn(2, n_seq, 6, generator=generator), th.randn(2, n_seq, 6, generator=generator))
    starts = (th.rand(n_seq * seq_len, generator=generator) < start_probability).float()
    if seq_len > 1 and 0 < start_probability < 1:
        assert 1 < starts.reshape(n_seq, seq_len)[:, 1:].any(dim=0).sum() < seq_len - 1
    if seq_len == 1 and 0 < start_probability < 1:
        assert 0 < starts.sum() < n_seq

    output, (hidden, cell) = MlpLstmPolicy._process_sequence(features, states, starts, lstm)
    reference, (ref_hidden, ref_cell) = RecurrentActorCriticPolicy._process_sequence(features, states, starts, lstm)

    assert output.shape == (n_seq * seq_len, 6)
    th.testing.assert_close(output, reference)
    th.testing.assert_close(hidden, ref_hidden)
    th.testing.assert_close(cell, ref_cell)


def test_policy_save_and_load_keep_the_lstm_size(tmp_path) -> None:
    policy = MlpLstmPolicy(spaces.Box(-1, 1, (3,)), spaces.Discrete(2), constant_schedule, lstm_hidden_size=12)
    policy.save(tmp_path / "policy.pt")
    loaded = MlpLstmPolicy.load(tmp_path / "policy.pt")
    assert loaded.lstm_actor.hidden_size == 12
    for (name, expected), (_, actual) in zip(policy.state_dict().items(), loaded.state_dict().items(), strict=True):
        assert th.equal(expected, actual), name
