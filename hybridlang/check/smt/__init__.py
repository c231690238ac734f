"""Methods bmc and induction: the IR encoded exactly in z3."""
