"""Design studies: parameter sweeps and payload-time Pareto fronts (issue 13)."""
