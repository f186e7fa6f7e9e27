"""What every certificate family shares: the Certificate record, the numpy re-check, the family protocol."""
