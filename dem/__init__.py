"""lyodrum: full DEM of the tumbling bed (mechanics, contact conduction, drying)."""
