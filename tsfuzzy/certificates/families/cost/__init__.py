"""Guaranteed-cost PDC: J = int (x^T Q x + u^T R u) dt <= x0^T P x0."""
