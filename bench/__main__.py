"""``python -m bench``: run every benchmark and print its figures."""

from __future__ import annotations

import sys

from . import solver_rtf


def main(argv: list[str] | None = None) -> int:
    return solver_rtf.main(argv)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
