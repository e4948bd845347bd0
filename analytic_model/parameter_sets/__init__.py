"""Named parameter sets shipped as TOML files (see analytic_model.parameters.named_set)."""
