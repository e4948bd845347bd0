"""The fire truck as an Exudyn multibody system (see the MBS issue)."""
