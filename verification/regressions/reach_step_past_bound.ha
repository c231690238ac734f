# FIXED (regression spec), was a precision bug (reach): the last flowpipe step runs past the property's bound and the
# property is checked on the whole step, so a true property is left unknown:
#   hybridlang check reach_step_past_bound.ha --method reach
#   -> unknown: "cannot show it holds near t in [1.954, 2.154]"
# x = 20 e^(-t/10) >= 20 e^(-0.2) = 16.375 for t <= 2: p holds (margin 0.075); x < 16.3 only
# after t = 2.08. Fix: clip the last step at the horizon, or skip the slices with t > bound.
# (verification task needle: cooling.)
system ReachStepPastBound
horizon 2
var x = 20
automaton A { initial mode M { flow { x' = -x / 10 } } }
property p: always x >= 16.3
