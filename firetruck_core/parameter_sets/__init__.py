"""Named parameter sets shipped as TOML files (see firetruck_core.parameters.named_set)."""
