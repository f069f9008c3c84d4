"""Analyses built on the model: critical gain, equilibria, stability, ..."""
