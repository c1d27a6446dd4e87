"""Input and output: validated TOML configuration, logs, trajectories, results, checkpoints."""
