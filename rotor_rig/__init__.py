"""rotor_rig: virtual test rig of the dual-disk rotor on oil-film bearings with rub-impact (Nan et al. 2025).

The version is the one ``pyproject.toml`` declares (``tests/unit/test_cli.py`` checks that the two agree).
"""

__version__ = "0.1.0"
