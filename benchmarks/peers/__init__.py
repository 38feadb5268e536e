"""The solvers a user might pick instead of fourier-planner, set up on the same problems."""
