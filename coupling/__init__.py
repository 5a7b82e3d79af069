"""lyodrum: scenes, statistics, validation, outputs; one entry point per command."""
