# FIXED (regression spec), was a bug (bmc counterexamples vs the replay contract): Counterexample.time is the instant z3
# picked, not the first failing instant of the run, so `simulate --replay` rejects a correct
# counterexample:
#   mkdir cex; hybridlang check bmc_replay_time.ha --method bmc --cex-dir cex
#   hybridlang simulate bmc_replay_time.ha --replay cex/p.json
#   -> "replay does NOT reproduce: property p is violated at t = 1.5, recorded t = 2" (exit 1)
# x = x0 + t, x0 in [0, 1]: p fails on every run, first at t = 1.5 - x0.
# (verification tasks ball and water_tank: 5 bmc counterexamples.)
system BmcReplayTime
horizon 2
var x = 0 in [0, 1]
automaton A { initial mode M { flow { x' = 1 } } }
property p: always x <= 1.5
