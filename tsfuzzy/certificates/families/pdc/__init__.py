"""PDC quadratic stability and the invariant ellipsoid: the LMIs of Wang, Tanaka & Griffin (1996)."""
