"""Sampled-data PDC certificates on the continuous model (the input-delay approach)."""
