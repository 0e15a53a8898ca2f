"""Identification from measurements: friction laws, FRF fitting, experimental maps, observer."""
