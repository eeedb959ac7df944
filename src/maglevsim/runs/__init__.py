"""One case, one run, per run kind (the layer above the solver and the model)."""
