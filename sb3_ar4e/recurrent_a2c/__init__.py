"""RecurrentA2C: A2C with an LSTM policy (the paper's A3C agent, run synchronously)."""

from sb3_ar4e.recurrent_a2c.buffers import RecurrentRolloutSamples, RecurrentSequenceRolloutBuffer
from sb3_ar4e.recurrent_a2c.policies import (
    CnnLstmPolicy,
    MlpLstmPolicy,
    SharedLstmActorCriticCnnPolicy,
    SharedLstmActorCriticPolicy,
)
from sb3_ar4e.recurrent_a2c.recurrent_a2c import RecurrentA2C

__all__ = [
    "CnnLstmPolicy",
    "MlpLstmPolicy",
    "RecurrentA2C",
    "RecurrentRolloutSamples",
    "RecurrentSequenceRolloutBuffer",
    "SharedLstmActorCriticCnnPolicy",
    "SharedLstmActorCriticPolicy",
]
