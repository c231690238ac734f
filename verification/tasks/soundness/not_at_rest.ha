# Soundness task (issue 11), family not_at_rest: flows that are 0 at t = 0 but depend on time,
# so the system is NOT at rest. Today `reach` takes the max/min/let forms for a run at rest and
# proves false properties (tests/check/SOUNDNESS_FINDINGS.md, W1); its manifest entry is commented
# out at the end of verification/manifest.toml until that is fixed.
#
# x1' = max(0, time - 1), x2' = -min(0, 1 - time) and x3' = r with let r = max(0, time - 1):
# each is (t - 1)^2 / 2 from t = 1 on (0 before); x(4) = 4.5, x = 1 at t = 1 + sqrt 2 = 2.4142.
# (The form x' = if time >= 1 then 1 else 0 is decided right today, and reach leaves every
# property of a spec with it open, so it is not here: tests/support/soundness_systems.py covers it.)
system SoundNotAtRest
horizon 4

var x1 = 0
var x2 = 0
var x3 = 0
let r = max(0, time - 1)

automaton C {
  initial mode A {
    flow { x1' = max(0, time - 1); x2' = -min(0, 1 - time); x3' = r }
  }
}

property tiny1: always x1 <= 0.1                       # FALSE (violated): from t = 1 + sqrt(0.2) = 1.447
property tiny2: always x2 <= 0.1 within 4              # FALSE (violated)
property tiny3: always x3 <= 0.1                       # FALSE (violated)
property one1: reachable x1 >= 1                       # TRUE (witnessed): at t = 2.4142
property one3_late: reachable x3 >= 1 within 2.4167    # TRUE (witnessed) (+0.1%)
property one3_early: reachable x3 >= 1 within 2.4118   # FALSE (unreachable) (-0.1%)
property zero_before: always x1 <= 0 within 0.999      # TRUE (proved): x1 = 0 up to t = 1
property top_above: always x1 <= 4.5045                # TRUE (proved) up to the horizon 4 only: x1(5) = 8
property top_below: always x1 <= 4.4955                # FALSE (violated): x1(4) = 4.5
