"""Parameter-dependent Lyapunov functions V = x^T P(alpha) x for every constant parameter of a box."""
