"""Finite elements of the rotor: Timoshenko shaft and rigid-disk matrices, and their fixed-order assembly
into the global M, K, G (MODEL.md §3–§5)."""
