# Verification task: a thermostat (linear flows with exponential closed forms -> reach).
#
# Off: x' = -k x; On: x' = k (30 - x). Off -> On at x <= 18, On -> Off at x >= 22.
# x0 in [19.5, 20.5], k in [0.09, 0.11].
#
# Closed forms (derived by hand):
#   Off from x0: x(t) = x0 e^(-k t); reaches 18 at t0 = ln(x0/18)/k in [0.7277, 1.4450]
#                (0.7277 at x0 = 19.5, k = 0.11; 1.4450 at x0 = 20.5, k = 0.09)
#   On from 18:  x(t) = 30 - 12 e^(-k t); reaches 22 after ln(12/8)/k in [3.686, 4.505]
#   Off from 22: reaches 18 after ln(22/18)/k in [1.824, 2.230]
#   So x decreases from x0 to 18, then cycles between 18 and 22: x in [18, 22] for all time
#   (x0 <= 20.5 < 22), and every run reaches 22 by t = 1.4450 + 4.5052 = 5.9502.
#   Up to t = 2: the first On phase lasts at most 2 - 0.7277 = 1.2723 s, so
#   x <= max(x0, 30 - 12 e^(-0.11 * 1.2723)) = max(x0, 19.567).
#   Up to t = 20: at most 7 jumps (x0 = 19.5, k = 0.11: 0.728, 4.414, 6.238, 9.924, 11.748,
#   15.434, 17.259).
system Thermostat
horizon 20

param k = 0.1 in [0.09, 0.11]
var x = 20 in [19.5, 20.5]

automaton Heater {
  initial mode Off {
    flow { x' = -k * x }
    jump On when x <= 18
  }
  mode On {
    flow { x' = k * (30 - x) }
    jump Off when x >= 22
  }
}

# TRUE: the band [18, 22] with 0.1 of room.
property band: always x >= 17.9 and x <= 22.1
# TRUE: the first two seconds stay below the top of the initial set (max 20.5 at t = 0).
property start_band: always x <= 20.51 within 2
# FALSE, only at the edge of the initial set: x0 in (20.45, 20.5] breaks it at t = 0.
property start_band_tightened: always x <= 20.45 within 2
# FALSE: tightened just past the true maximum 22 (every run reaches 22 by t = 5.95).
property band_tightened: always x <= 21.99
# TRUE: the heater is on by t0 <= 1.4450.
property heats: eventually Heater.On within 1.5
# FALSE, only near the corner x0 = 20.5, k = 0.09: needs x0 > 18 e^(1.4 k) (20.417 at k = 0.09).
property heats_early: eventually Heater.On within 1.4
# WITNESSED: e.g. x0 = 19.5, k = 0.11 reaches 21.9 in On at t = 4.30.
property nearly_off: reachable Heater.On and x >= 21.9 within 5
# UNREACHABLE: x never goes below 18.
property too_cold: reachable x <= 17.95
