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
SLOW = frozenset({})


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
