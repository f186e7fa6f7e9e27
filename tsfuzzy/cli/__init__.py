"""The ``tsfuzzy`` command."""
