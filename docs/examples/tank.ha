# A network: Valve (a controller) and Plant (the physics) share the variable level.
system Tank
horizon 20

param inflow = 2                  # [m^3/s] while the valve is open
param outflow = 1                 # [m^3/s] always
var level = 2 in [1.5, 2.5]       # top-level: read by both, flows from Plant only

automaton Valve {
  initial mode Open { jump Closed when level >= 3 }
  mode Closed { jump Open when level <= 1 }
}

automaton Plant {
  initial mode Run {
    flow { level' = (if Valve.Open then inflow else 0) - outflow }
  }
}

property safe: always level in [0.5, 3.5]
