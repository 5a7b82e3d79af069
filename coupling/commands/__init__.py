"""One module per command: run(scene, args) -> int (see coupling.run)."""
