# Soundness task (issue 11), family harmonic: the oscillator x = sin t, y = cos t.
#
# x' = y, y' = -x from (0, 1). Up to the horizon 5 > 3 pi / 2: max x = 1 (t = pi/2),
# min x = -1 (t = 3 pi / 2), x^2 + y^2 = 1 throughout. x >= 0.999 first at
# t = asin(0.999) = 1.5260712 (the window x >= 0.999 is 2 acos(0.999) = 0.0894 wide).
system SoundHarmonic
horizon 5

var x = 0
var y = 1

automaton C {
  initial mode A { flow { x' = y; y' = -x } }
}

property max_above: always x <= 1.001                    # TRUE (proved)
property max_below: always x <= 0.999                    # FALSE (violated)
property min_below: always x >= -1.001                   # TRUE (proved)
property min_above: always x >= -0.999                   # FALSE (violated)
property energy_above: always x^2 + y^2 <= 1.001         # TRUE (proved)
property energy_below: always x^2 + y^2 >= 0.999         # TRUE (proved)
property top_late: reachable x >= 0.999 within 1.5276    # TRUE (witnessed): at 1.5260712 (+0.1%)
property top_early: reachable x >= 0.999 within 1.5245   # FALSE (unreachable) (-0.1%)
