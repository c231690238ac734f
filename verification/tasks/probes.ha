# Verification task: soundness probes for the polynomial methods -- failures that sampling can
# step over (a needle thinner than the sample spacing) or that happen at one instant of one
# run (a guard that is only touched).
#
# Lin:  y = y0 + t, y0 in [1, 2]. Every run passes through y = 3 (at
#       t = 3 - y0 in [1, 2]), so it enters the needle y in [3, 3.0001] for 0.0001 s; the
#       falsifier samples every T/2000 = 0.002 s, 20 times coarser.
# Ball: h = v0 t - t^2/2, v0 in [0.9, 1]: the apex v0^2/2 is in [0.405, 0.5], so the guard
#       h >= 0.5 holds exactly at t = 1 for v0 = 1 only (touched, not crossed). Jumps are urgent,
#       so that single run jumps to Touched at t = 1: graze is FALSE, by a run that no simulation
#       with root finding on sign changes reproduces.
system Probes
horizon 4

var y = 1 in [1, 2]
var h = 0
var v = 1 in [0.9, 1]

automaton Lin {
  initial mode M { flow { y' = 1 } }
}

automaton Ball {
  initial mode Up {
    flow { h' = v; v' = -1 }
    jump Touched when h >= 0.5
  }
  mode Touched { }
}

# FALSE for every run: y passes through the needle at t = 3 - y0.
property needle: always not (y in [3, 3.0001])
# FALSE, at the single point v0 = 1 (t = 1).
property graze: always not Ball.Touched
# TRUE: the apex is at most 0.5.
property apex: always h <= 0.5
