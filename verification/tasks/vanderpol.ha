# Verification task: the Van der Pol oscillator (ARCH-COMP NLN benchmark, mu = 1 -> reach).
#
# x' = y, y' = mu (1 - x^2) y - x, x0 in [1.25, 1.55], y0 in [2.35, 2.45], T = 7; the
# published safety specification is y < 2.75 (unsafe y >= 2.75) up to t = 7.
#
# No closed form: the bounds below are numerical (verification/derive.py vanderpol: DOP853,
# rtol 1e-12, a 41 x 41 grid of the initial box, its edges included, maximum of y over t in
# [0, 7], sampled every 1e-4):
#   every run approaches the limit cycle and its y peaks again near t = 6.5 at 2.67833
#   (corner x0 = 1.25, y0 = 2.35) to 2.67868 (corner x0 = 1.55, y0 = 2.45, at t = 6.554); the
#   start is lower (y0 <= 2.45 and y' < 0 at t = 0 on the whole box). So max y = 2.67868.
system VanDerPol
horizon 7

const mu = 1
var x = 1.4 in [1.25, 1.55]
var y = 2.4 in [2.35, 2.45]

automaton Oscillator {
  initial mode Run {
    flow { x' = y; y' = mu * (1 - x^2) * y - x }
  }
}

# TRUE (ARCH-COMP VDP, mu = 1): safe up to t = 7.
property safe: always y < 2.75 within 7
# TRUE: tightened towards the maximum 2.67868 (margin 0.021).
property safe_tight: always y < 2.7 within 7
# FALSE for every run: below the smallest peak 2.67833.
property safe_tightened: always y < 2.678 within 7
# FALSE, only near the corner x0 = 1.55, y0 = 2.45: the peak reaches 2.67866 on 60 of the
# 1681 grid points, all with x0 >= 1.5275 and y0 >= 2.3925 (3.6% of the box).
property safe_corner: always y < 2.67866 within 7
