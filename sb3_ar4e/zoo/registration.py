"""Makes RecurrentA2C one of the zoo's algorithms, as ``recurrent_a2c``."""

from __future__ import annotations

from rl_zoo3.utils import ALGOS

from sb3_ar4e.recurrent_a2c import RecurrentA2C

#: The zoo's name for each algorithm this package adds.
ZOO_ALGORITHMS = {"recurrent_a2c": RecurrentA2C}


def register_algorithms() -> None:
    """Add :data:`ZOO_ALGORITHMS` to ``rl_zoo3.utils.ALGOS``, which the zoo's train, enjoy and optimize read;
    call it before their argument parsers are built. Calling it again changes nothing."""
    ALGOS.update(ZOO_ALGORITHMS)
