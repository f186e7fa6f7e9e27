"""Norm-bounded uncertainty A_i + H F(t) E, ||F(t)|| <= 1: one quadratic certificate for every such F."""
