"""Fuzzy Lyapunov functions V = x^T (sum_k h_k P_k) x with bounded membership rates."""
