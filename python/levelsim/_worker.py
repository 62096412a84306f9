"""A sweep's worker process (``python -m levelsim._worker BASE``): reads one case per stdin
line, answers one line per case on stdout, until stdin closes (the protocol of
``levelsim sweep-worker``; :func:`levelsim.sweep` starts these)."""

import sys

from levelsim import _levelsim


def main() -> int:
    if len(sys.argv) != 2:
        print("usage: python -m levelsim._worker BASE_SCENARIO", file=sys.stderr)
        return 2
    _levelsim.sweep_worker(sys.argv[1])
    return 0


if __name__ == "__main__":
    sys.exit(main())
