"""The certificate families, one folder each, and their registry."""
