"""The results page's rank test (docs/results/rank_test.py): its ranks and exact p on cases counted by hand."""

import importlib.util
from pathlib import Path

import pytest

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


def _run_with_successes(run: Path, successes: list[int]) -> Path:
    """A run directory whose episodes.csv ends one episode per 100 steps with these successes."""
    run.mkdir()
    rows = [f"{100 * (i + 1)},{s},525,{s},0.0,0,1.0" for i, s in enumerate(successes)]
    header = "step,extrinsic_return,length,success,intrinsic_return,env,time_s"
    (run / "episodes.csv").write_text("\n".join([header, *rows]) + "\n")
    return run


def test_a_run_directory_counts_its_first_step_at_the_threshold_over_a_full_200_episodes(tmp_path):
    # 49 successes in the last 200 is 24.5%; the 50th, the 210th episode (step 21,000), lifts them to 25%
    reached = _run_with_successes(tmp_path / "reached", [0] * 100 + [1] * 49 + [0] * 60 + [1])
    assert rank_test.first_step_at(reached, 0.25) == 21_000.0
    # 50 early successes reach 25% only once 200 episodes have ended, not at the 50th
    early = _run_with_successes(tmp_path / "early", [1] * 50 + [0] * 150)
    assert rank_test.first_step_at(early, 0.25) == 20_000.0
    missed = _run_with_successes(tmp_path / "missed", [1] * 40 + [0] * 300)
    assert rank_test.first_step_at(missed, 0.25) is None
    assert rank_test.steps([str(reached), str(missed), "382", "never"]) == [21.0, float("inf"), 382.0, float("inf")]


def test_a_value_that_is_no_count_and_no_run_is_refused_by_name():
    with pytest.raises(SystemExit, match="'no-such-run': expected a step count in thousands"):
        rank_test.steps(["no-such-run"])
