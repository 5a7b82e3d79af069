"""Studies over many runs: validation against DEM, comparisons, sweeps, the accuracy ladder."""
