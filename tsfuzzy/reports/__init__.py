"""Reports: the paper reproduction, certificate and design reports."""
