"""The test suite's markers and its shared folders.

- ``slow``: the long proofs and runs (the verification campaign's slow tasks, the paper's PD
  robots, the 10,000-mode spec). Skipped by the README's test command; run them with
  ``python -m pytest -m slow`` or ``HYBRIDLANG_SLOW=1 python -m pytest``. A test is slow when it
  carries the marker or when its node id is listed in ``SLOW`` below: the one place that says
  which tests are long.
- ``fuzz``: long randomized campaigns, deselected by default (pyproject's ``addopts``); run them
  with ``python -m pytest -m fuzz``.

``support/`` (helpers and data shared by the tests) is put on ``sys.path``: tests import
``paths``, ``sampling``, ``cli_run``, ... from there.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "support"))

# node ids (relative to tests/; with or without the parameters) of the tests that take long on
# the idle 2-core machine (pytest --durations); marked slow here rather than in each file. The
# verification campaign (verification/run.py) runs every task; the test command keeps its
# quick ones.
SLOW = frozenset(
    {
        "check/test_verification.py::test_campaign_task[parking_pd_tight_fast]",
        "check/test_verification.py::test_campaign_task[vanderpol]",
        "check/test_verification.py::test_campaign_task[probes]",
        "check/test_verification.py::test_campaign_task[drag_ball]",
        "check/test_verification.py::test_campaign_task[fischer]",
        "check/test_verification.py::test_campaign_task[water_tank]",
        "check/test_verification.py::test_campaign_task[ball]",
        "check/test_verification.py::test_campaign_task[fischer_broken]",
        "check/test_verification.py::test_campaign_task[parking_third_car]",
        "check/test_verification.py::test_campaign_task[needle]",
        "check/test_verification.py::test_campaign_task[following_ideal]",
        "check/test_verification.py::test_campaign_task[parking_tight_fast]",
        "check/test_reach.py::test_pd_parking_proofs_survive_sampled_simulations_and_their_tightened_twins_fail",
        "check/test_reach.py::test_pd_following_proofs_on_a_quarter_of_the_start_set_survive_sampled_simulations",
        "check/test_reach.py::test_van_der_pol_is_proved_safe_and_no_run_sampled_outside_the_initial_set_refutes_it",
        "check/test_reach.py::test_ideal_parking_proofs_survive_sampled_simulations",
        "check/test_rescale.py::test_a_box_whose_crossing_spreads_too_far_is_split_where_it_stands",
        "check/test_rescale.py::test_the_state_on_the_surface_encloses_the_closed_form",
        "check/test_rescale.py::test_without_the_rescaling_the_correlation_is_lost",
        "check/test_rescale.py::test_a_spread_crossing_keeps_its_crossing_time_a_function_of_the_start",
        "check/test_lohner.py::test_the_spread_crossing_halved_where_it_stands_gives_the_same_verdicts",
        "check/test_lohner.py::test_a_crossing_spread_over_many_steps_is_gathered_soundly",
        "check/test_reach.py::test_following_bounds_at_their_truths",
        "check/test_reach_orders.py::test_the_true_bounds_are_proved_and_the_tightened_ones_never[(2, 5)]",
        "check/test_remainders.py::test_laub_loomis_w005_flowpipe_holds_every_scipy_run_and_a_tightened_bound_is_not_proved",
        "check/test_reach_orders.py::test_every_scipy_run_lies_in_the_flowpipe_segments_of_its_time[(1, 6)]",
        "check/test_reach_orders.py::test_every_scipy_run_lies_in_the_flowpipe_segments_of_its_time[(2, 5)]",
        "check/test_validate.py::test_a_point_run_too_coarse_at_the_default_order_is_validated_at_the_precise_one",
        "frontend/test_limits.py::test_ten_thousand_modes",
        "frontend/test_limits.py::test_a_fifty_megabyte_file_of_comments_is_read_in_bounded_memory",
        "frontend/test_limits.py::test_long_sums_and_products_are_regrouped_not_refused[20000]",
        "frontend/test_limits.py::test_a_one_megabyte_line_of_statements",
        "sim/test_faults.py::test_robertson_over_a_long_horizon_advises_an_implicit_method",
        "sim/test_faults.py::test_robertson_to_forty_matches_the_reference",
    }
)


def slow_requested(config: pytest.Config) -> bool:
    return os.environ.get("HYBRIDLANG_SLOW") == "1" or "slow" in (config.getoption("markexpr", "") or "")


@pytest.hookimpl(tryfirst=True)  # before -m selects on the markers
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    here = Path(__file__).resolve().parent
    run_slow = slow_requested(config)
    skip = pytest.mark.skip(reason="slow: run with -m slow or HYBRIDLANG_SLOW=1")
    for item in items:
        path, _, name = item.nodeid.partition("::")
        relative = os.path.relpath(Path(config.rootpath, path), here).replace(os.sep, "/")
        key = f"{relative}::{name}"
        if key in SLOW or key.split("[")[0] in SLOW:
            item.add_marker(pytest.mark.slow)
        if not run_slow and item.get_closest_marker("slow") is not None:
            item.add_marker(skip)


@pytest.fixture
def small_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    """Ensembles of a few runs split over the workers too (by default fewer runs than
    ``MIN_RUNS_PER_CHUNK`` per chunk are simulated in the calling process)."""
    from hybridlang.sim.ensemble import lockstep

    monkeypatch.setattr(lockstep, "MIN_RUNS_PER_CHUNK", 1)
