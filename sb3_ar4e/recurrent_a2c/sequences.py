"""LSTM evaluation of ``n_seq`` sequences whose states reset at episode starts, without padding.

Layout (sb3-contrib's): inputs are flat and sequence-major, index ``seq * seq_len + t``; states are
(n_layers, n_seq, hidden). During a rollout ``seq_len`` is 1 and the sequences are the envs; in ``train()``
they are the envs' whole rollouts.
"""

from __future__ import annotations

import torch as th
from torch import nn
from torch.nn import functional as F

LSTMStates = tuple[th.Tensor, th.Tensor]


def lstm_sequences(
    features: th.Tensor, lstm_states: LSTMStates, episode_starts: th.Tensor, lstm: nn.LSTM
) -> tuple[th.Tensor, LSTMStates]:
    """Run ``lstm`` over ``n_seq`` sequences, zeroing a sequence's state where its episode starts.

    The time axis is cut before every step where any sequence starts an episode; each segment is one
    full-sequence LSTM call (no reset can occur inside it), so the Python loop runs once per such step,
    not once per time step. A single step takes the cheaper :func:`lstm_step`.

    :param features: inputs, shape (n_seq * seq_len, input_size)
    :param lstm_states: hidden and cell states before the first step
    :param episode_starts: 1.0 where an input is the first of an episode, shape (n_seq * seq_len,)
    :param lstm: the LSTM (sequence-first)
    :return: outputs in the order of ``features``, and the states after the last step
    """
    n_seq = lstm_states[0].shape[1]
    if features.shape[0] == n_seq and _steppable(lstm):
        return lstm_step(features, lstm_states, episode_starts, lstm)
    features_sequence = features.reshape((n_seq, -1, lstm.input_size)).swapaxes(0, 1)
    episode_starts = episode_starts.reshape((n_seq, -1)).swapaxes(0, 1)
    reset_steps = th.nonzero(episode_starts[1:].any(dim=1)).flatten().add(1).tolist()
    boundaries = [0, *reset_steps, features_sequence.shape[0]]

    hidden, cell = lstm_states
    outputs = []
    for start, end in zip(boundaries[:-1], boundaries[1:], strict=True):
        keep = (1.0 - episode_starts[start]).view(1, n_seq, 1)
        output, (hidden, cell) = lstm(features_sequence[start:end], (keep * hidden, keep * cell))
        outputs.append(output)
    # (seq_len, n_seq, hidden) -> (n_seq * seq_len, hidden), back to the inputs' order
    return th.cat(outputs).transpose(0, 1).flatten(start_dim=0, end_dim=1), (hidden, cell)


def lstm_step(
    features: th.Tensor, lstm_states: LSTMStates, episode_starts: th.Tensor, lstm: nn.LSTM
) -> tuple[th.Tensor, LSTMStates]:
    """One time step of every sequence with ``lstm``'s weights, layer by layer.

    On CPU, ``nn.LSTM``'s call costs about twice these two matrix products for a single step, and the
    rollout makes one such call per env step.

    :param features: inputs of the step, shape (n_seq, input_size)
    :param lstm_states: states before the step, each (n_layers, n_seq, hidden)
    :param episode_starts: 1.0 where the input is the first of an episode, shape (n_seq,)
    :param lstm: the LSTM whose weights are used
    :return: the last layer's output (n_seq, hidden) and the new states
    """
    keep = (1.0 - episode_starts).view(-1, 1)
    layer_input, hiddens, cells = features, [], []
    for layer in range(lstm.num_layers):
        w_ih, w_hh, b_ih, b_hh = (
            getattr(lstm, f"{name}_l{layer}") for name in ("weight_ih", "weight_hh", "bias_ih", "bias_hh")
        )
        gates = F.linear(layer_input, w_ih, b_ih) + F.linear(keep * lstm_states[0][layer], w_hh, b_hh)
        input_gate, forget_gate, cell_gate, output_gate = gates.chunk(4, dim=1)  # nn.LSTM's gate order
        cell = th.sigmoid(forget_gate) * keep * lstm_states[1][layer] + th.sigmoid(input_gate) * th.tanh(cell_gate)
        layer_input = th.sigmoid(output_gate) * th.tanh(cell)
        hiddens.append(layer_input)
        cells.append(cell)
    return layer_input, (th.stack(hiddens), th.stack(cells))


def _steppable(lstm: nn.Module) -> bool:
    """Whether :func:`lstm_step` computes exactly what ``lstm`` would (a plain, unidirectional nn.LSTM)."""
    return (
        isinstance(lstm, nn.LSTM)
        and lstm.bias
        and lstm.proj_size == 0
        and not lstm.bidirectional
        and not lstm.batch_first
        and (lstm.dropout == 0 or not lstm.training)
    )
