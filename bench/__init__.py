"""Benchmarks of rotor_rig. Each prints its figure as a ratio against a baseline run in the same process."""
