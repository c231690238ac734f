"""The one intermediate representation, and the walkers every backend shares (printing, evaluation,
derivatives, three-valued logic, the rest rule, exact polynomials)."""
