"""Method reach: set-based reachability with Taylor-model flowpipes."""
