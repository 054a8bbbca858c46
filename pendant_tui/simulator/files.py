"""Simulator module: files (placeholder until built)."""
