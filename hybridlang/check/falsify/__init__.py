"""Method falsify: properties monitored on simulated runs, the search, counterexample files."""
