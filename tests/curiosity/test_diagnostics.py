"""MeansSincePop: the means of a factor's diagnostics since the last pop."""

from sb3_ar4e.curiosity.diagnostics import MeansSincePop


def test_each_name_gets_the_mean_of_its_values_since_the_last_pop():
    means = MeansSincePop()
    for value in (1.0, 2.0, 6.0):
        means.add("loss", value)
    means.add("accuracy", 0.5)
    assert means.pop() == {"loss": 3.0, "accuracy": 0.5}
    assert means.pop() == {}  # starts afresh
    means.add("loss", 4.0)
    assert means.pop() == {"loss": 4.0}
