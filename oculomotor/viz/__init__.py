"""Pictures of runs: paper-style matplotlib figures."""
