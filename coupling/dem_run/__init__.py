"""Running the DEM for a scene: set-up, stability guards, the thermal run, heat-path inputs, flow statistics."""
