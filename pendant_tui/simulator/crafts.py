"""Simulator module: crafts (placeholder until built)."""
