"""lyodrum: the reduced stochastic bead-state model and the shared bead law."""
