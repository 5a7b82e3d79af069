"""The scene: TOML with units -> validated settings -> what the models need."""
