"""The estimate: reduced and penetration runs, batch ends, indicators."""
