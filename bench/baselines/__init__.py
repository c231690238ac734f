"""Hand-written scipy programs for the benchmarked systems, the way a user would write them
without hybridlang: one right-hand side, one event function per phase, ``solve_ivp`` with a
terminal event, the reset applied by hand, then the next ``solve_ivp`` call.

Each module's ``simulate(...)`` returns ``(t_end, state)`` with the state in the order of the
spec's variables, so the benchmark can compare end states with hybridlang's.
"""
