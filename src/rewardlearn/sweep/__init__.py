"""Experiment sweeps: a TOML grid of cells run serially or as Ray tasks, stored resumably."""
