"""The results page's rank test (docs/results/rank_test.py): its ranks and exact p on cases counted by hand."""

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "docs" / "results" / "rank_test.py"
spec = importlib.util.spec_from_file_location("rank_test", SCRIPT)
rank_test = importlib.util.module_from_spec(spec)
spec.loader.exec_module(rank_test)


def test_p_counts_the_splits_whose_first_group_ranks_at_least_as_well():
    # ranks 1, 2 against 3, 4: of the 6 splits only {1, 2} has a rank sum <= 3
    assert rank_test.p_value([10.0, 20.0], [30.0, 40.0]) == (1, 6)
    # ranks 3, 4: every split's sum is <= 7
    assert rank_test.p_value([30.0, 40.0], [10.0, 20.0]) == (6, 6)


def test_ties_share_their_mean_rank_and_a_first_arm_never_ranks_last():
    assert rank_test.ranks([5.0], [5.0, 7.0]) == [1.5, 1.5, 3.0]
    never = rank_test.steps(["never"])
    assert rank_test.ranks(never, never + [7.0]) == [3.0, 2.0, 1.0]
    assert rank_test.ranks(never + never, [7.0]) == [2.5, 2.5, 1.0]
    # the documented maze screens: the gate's three seeds and paid moves' four against the default's five
    assert rank_test.p_value(
        rank_test.steps(["187", "204", "208"]), rank_test.steps(["197", "217", "271", "383", "never"])
    ) == (4, 56)
    assert rank_test.p_value(
        rank_test.steps(["119", "138", "166", "never"]), rank_test.steps(["197", "217", "271", "383", "never"])
    ) == (18, 126)
