"""bench/ab_live.py's bookkeeping (the live runs themselves need a roscore:
the tool is run by hand, as bench/README says)."""

import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench"))
import ab_live  # noqa: E402


def test_the_summary_pairs_runs_in_order_and_drops_a_pair_with_a_failed_run():
    summary = ab_live.summarize([2.0, 2.4, None, 2.2], [1.8, 2.5, 1.0, 2.1])
    assert summary["pairs"] == 3  # the third pair lost its A run
    assert summary["a"] == 2.2 and summary["b"] == 2.1  # medians of (2.0, 2.4, 2.2) and (1.8, 2.5, 2.1)
    assert summary["a_range"] == (2.0, 2.4) and summary["b_range"] == (1.8, 2.5)
    assert summary["b_better"] == 2  # 1.8 < 2.0 and 2.1 < 2.2, not 2.5 against 2.4
    assert summary["change"] == pytest.approx(2.1 / 2.2 - 1.0)


def test_a_summary_with_no_complete_pair_says_so():
    summary = ab_live.summarize([None, 2.0], [1.5, None])
    assert (summary["pairs"], summary["a"], summary["b"], summary["change"]) == (0, None, None, None)


def test_environment_settings_are_name_equals_value():
    assert ab_live.parse_env(["NUMBA_OPT=1", "EMPTY=", "URL=a=b"]) == {"NUMBA_OPT": "1", "EMPTY": "", "URL": "a=b"}
    for bad in ("NUMBA_OPT", "=1"):
        with pytest.raises(ValueError):
            ab_live.parse_env([bad])


def test_a_side_is_a_built_tree_or_its_setup_file(tmp_path):
    setup = tmp_path / "build" / "ws" / "devel" / "setup.bash"
    setup.parent.mkdir(parents=True)
    setup.write_text("# a devel space\n")
    assert ab_live.setup_file(str(tmp_path)) == str(setup)
    assert ab_live.setup_file(str(setup)) == str(setup)
    with pytest.raises(ValueError, match="make build"):
        ab_live.setup_file(str(tmp_path / "elsewhere"))
