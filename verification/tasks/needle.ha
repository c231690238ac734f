# Verification task: a soundness probe for reach -- a needle thinner than the falsifier's
# sample spacing, on a flow without a polynomial closed form.
#
# x' = -k x, x0 in [19.5, 20.5], k in [0.09, 0.11]: x(t) = x0 e^(-k t) decreases through
# 18.5 at t = ln(x0/18.5)/k in [0.4766, 1.1016] < 2 on every run, so every run enters the needle
# x in [18.5, 18.50005] for about 0.00005 / (k x) = 2.7e-5 s; the samples of the falsifier are
# T/2000 = 0.001 s apart, so a given run shows it in one sample in about 37.
system Needle
horizon 2

param k = 0.1 in [0.09, 0.11]
var x = 20 in [19.5, 20.5]

automaton Cool {
  initial mode M { flow { x' = -k * x } }
}

# FALSE for every run.
property needle: always not (x in [18.5, 18.50005])
# TRUE: x decreases from x0 <= 20.5 (bound 20.51) and stays above 19.5 e^(-0.22) = 15.649 up to t = 2.
property cooling: always x <= 20.51 and x >= 15.6
