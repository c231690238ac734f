"""Ensembles: many runs in lockstep (vectorized DOP853 steps, the rules of an instant over arrays)."""
