"""``python -m rotor_rig.cli``: the ``rotor-rig`` command line, as ``python -m rotor_rig``."""

import sys

from . import main

# Guarded so that importing this module (pytest --doctest-modules does) does not run the CLI.
if __name__ == "__main__":
    sys.exit(main())
