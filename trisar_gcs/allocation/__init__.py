"""Task allocation: the paper's cost function, the GA and the greedy baseline behind one interface.

Pure and seeded: imports no socket, zenoh, jsbsim, pymavlink or clock except perf_counter for the
reported wall time.
"""
