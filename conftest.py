"""pytest, for both Python test folders (tests/python: the FMUs in other tools; python/tests:
the Python package): under CI a skipped test is a failure."""
import os

import pytest

# Under CI a skipped test is a failure: every test must run there (`-rs` lists the reasons).
_skipped = []


def pytest_runtest_logreport(report):
    if report.skipped:
        _skipped.append(report.nodeid)


def pytest_sessionfinish(session, exitstatus):
    if os.environ.get("CI") and _skipped:
        print(f"\nCI: {len(_skipped)} test(s) skipped, which CI does not allow: {_skipped}")
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
