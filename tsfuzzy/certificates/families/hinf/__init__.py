"""The L2 gain (H-infinity) of the PDC loop: the bounded real lemma."""
