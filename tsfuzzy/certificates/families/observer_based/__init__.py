"""Observer-based PDC: a TS observer and the PDC law on its estimate, certified on the joint loop."""
