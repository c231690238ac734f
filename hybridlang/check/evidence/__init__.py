"""Evidence for a counterexample, independent of the simulator that found it."""
