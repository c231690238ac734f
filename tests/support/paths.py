"""The repository's folders, for the tests."""

from pathlib import Path

SUPPORT = Path(__file__).resolve().parent  # tests/support: helpers and data
TESTS = SUPPORT.parent
ROOT = TESTS.parent  # the repository
