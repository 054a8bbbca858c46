"""Simulator module: jobs (placeholder until built)."""
