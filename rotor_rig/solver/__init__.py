"""Time integration of the reduced rotor: the numba Rosenbrock kernel (`kernel`), its tableaus, and the
`Simulator` that advances it chunk by chunk with force parameters that may change between chunks."""
