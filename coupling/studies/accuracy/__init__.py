"""What accuracy costs in time (docs/outputs.md §6): a ladder of settings
per knob, each compared with that knob's reference, within one wall-time budget.

A knob's settings run from the cheapest to the finest. Its reference is its finest setting that
ran (said in `reference`), except where the knob is about something else (the scikit-sundae
solver, the stochastic contact model, the full DEM). Each row holds the drying end, its relative
error against the reference and the largest differences of the `X_mean` and `X_max` curves
(`coupling.studies.compare.curve_differences`, over the span both runs cover).

Budget: before a row runs, its wall time is estimated from a scaling law (cost proportional to
the work: beads x replicates / macro step for the reduced model, bead-steps for the DEM) with
the rate measured by the pilot (a default estimate of the scene) and updated by every row that
ran. A row that does not fit the budget left to its knob (an equal share of what is left) is
listed in `omitted` with its estimate; so is a knob whose reference could not run, and every
setting that cannot give numbers. The study may overrun its budget by one row's estimation
error, plus the pilot, which always runs.
"""
