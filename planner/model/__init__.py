"""What to plan and what came out, no numerics: basis, obstacles, targets, Problem, Result (layer 2)."""
