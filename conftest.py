"""pytest, for both Python test folders (tests/python: the FMUs in other tools; python/tests:
the Python package): in strict mode (under CI, and in `bash tests/run` unless
`LEVELSIM_ALLOW_SKIP=1`) a skip is a failure, a skipped test and a skipped module
(`pytest.importorskip` at collection) alike."""
import os

import pytest

# the pytester fixture, for tests/python/test_conftest.py (the no-skip rule's own test)
pytest_plugins = ["pytester"]


def strict() -> bool:
    """Every test must run: under CI, or when `tests/run` sets `LEVELSIM_STRICT=1`."""
    return bool(os.environ.get("CI") or os.environ.get("LEVELSIM_STRICT"))


_skipped = []


def pytest_collectreport(report):
    # a module-level `pytest.importorskip` skips the whole module at collection: its tests
    # never reach pytest_runtest_logreport
    if report.skipped:
        _skipped.append(f"{report.nodeid} (at collection)")


def pytest_runtest_logreport(report):
    if report.skipped:
        _skipped.append(report.nodeid)


def pytest_sessionfinish(session, exitstatus):
    if strict() and _skipped:
        print(
            f"\nstrict mode (CI or LEVELSIM_STRICT): {len(_skipped)} skip(s), which it does not "
            f"allow (LEVELSIM_ALLOW_SKIP=1 bash tests/run allows them locally): {_skipped}"
        )
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
