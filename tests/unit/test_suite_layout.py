"""The test suite's own layout: pytest imports each test module by its basename (the test folders are no
packages), so two test files of one name fail collection in a clean checkout ("import file mismatch")."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]


def test_test_file_names_are_unique() -> None:
    names = Counter(p.name for p in TESTS.rglob("test_*.py"))
    assert not sorted(n for n, c in names.items() if c > 1)
