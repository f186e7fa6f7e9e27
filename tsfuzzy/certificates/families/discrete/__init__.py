"""Discrete-time PDC: x(k+1) = sum h_i (A_i x + B_i u), V(k+1) <= sigma^2 V(k)."""
