"""The no-skip rule of the root conftest.py: in strict mode a skipped test and a module skipped
at collection (`pytest.importorskip` of a module that fails to import) fail the session; with
strict mode off they are reported skips and the session passes."""
from pathlib import Path

import pytest

CONFTEST = (Path(__file__).resolve().parents[2] / "conftest.py").read_text()

MODULE_SKIP = """
import pytest
pytest.importorskip("levelsim_no_such_module")

def test_never_collected():
    pass
"""

TEST_SKIP = """
import pytest

def test_skipped():
    pytest.skip("a reason")

def test_runs():
    pass
"""


def session(pytester, monkeypatch, source: str, env: dict):
    for k in ("CI", "LEVELSIM_STRICT"):
        monkeypatch.delenv(k, raising=False)
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    pytester.makeconftest(CONFTEST)
    pytester.makepyfile(test_it=source)
    return pytester.runpytest_subprocess("-rs")


@pytest.mark.parametrize("env", [{"CI": "true"}, {"LEVELSIM_STRICT": "1"}])
@pytest.mark.parametrize("source", [MODULE_SKIP, TEST_SKIP], ids=["at-collection", "in-a-test"])
def test_a_skip_fails_in_strict_mode(pytester, monkeypatch, source, env):
    r = session(pytester, monkeypatch, source, env)
    assert r.ret == pytest.ExitCode.TESTS_FAILED, r.stdout.str()
    r.stdout.fnmatch_lines(["*strict mode*1 skip(s)*test_it.py*"])


@pytest.mark.parametrize("source", [MODULE_SKIP, TEST_SKIP], ids=["at-collection", "in-a-test"])
def test_a_skip_is_reported_but_passes_outside_strict_mode(pytester, monkeypatch, source):
    r = session(pytester, monkeypatch, source, {})
    assert r.ret in (pytest.ExitCode.OK, pytest.ExitCode.NO_TESTS_COLLECTED), r.stdout.str()
    r.stdout.fnmatch_lines(["*SKIPPED*"])
    assert "strict mode" not in r.stdout.str()
