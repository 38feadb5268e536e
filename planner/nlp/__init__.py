"""A Problem as differentiable functions of the decision vector x: program, costs, constraints (layer 4)."""
