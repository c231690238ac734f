# A water tank with a pump that takes 2 s to react (Alur et al.): the level rises at 1 while the
# pump is on, falls at 2 while it is off. It switches off at 10 and on at 5; the clock c measures
# the delay. From x0 <= 10 the level peaks at 12, from x0 in (10, 11] at x0 + 2 (the pump switches
# off at once): the maximum is 13, reached only from the corner x0 = 11 of the initial set. The
# level falls to 5 - 2 * 2 = 1 at the end of every SwitchingOn, and the start is >= 1: min = 1.
system WaterTank
horizon 30
var x = 2 in [1, 11]
var c = 0

automaton Pump {
  initial mode On { flow { x' = 1; c' = 1 }; jump SwitchingOff when x >= 10 do { c := 0 } }
  mode SwitchingOff { flow { x' = 1; c' = 1 }; jump Off when c >= 2 }
  mode Off { flow { x' = -2; c' = 1 }; jump SwitchingOn when x <= 5 do { c := 0 } }
  mode SwitchingOn { flow { x' = -2; c' = 1 }; jump On when c >= 2 }
}

property bounds: always x >= 1 and x <= 13
property high_tight: always x <= 12.9
property low_tight: always x >= 1.01
property overflow: reachable x > 13
property near_top: reachable x >= 12.95
# x0 = 1 reaches 10 at t = 9 and Off at t = 11; every other start gets there sooner
property off_in_time: eventually Pump.Off within 11
property off_too_soon: eventually Pump.Off within 10.9
