# Verification task: Fischer's protocol with A > B (mutual exclusion fails).
#
# A = 1.1, B = 1, C = 2. By hand: if both processes read id == 0 at t = 0 and
# a_last - a_first > B, the first writer checks at a_first + B < a_last, still sees its own id
# and enters CS; the last writer writes afterwards and enters CS at a_last + B, while the first
# is still inside (until a_first + B + C > a_last + B). So mutual exclusion fails exactly for
# |a1 - a2| > 1, two small corners of the parameter box [0, 1.1]^2 (0.8% of it); in the
# simulator's order a1 = 0 lets P1 write before P2 reads, so the corner a1 = 0, a2 = 1.1 is
# safe there and the corner a1 = 1.1, a2 = 0 is the counterexample.  Both are in CS
# from a_last + B on, e.g. a1 = 1.1, a2 = 0: P2 in CS on [1, 3], P1 from 2.1.
system FischerBroken
import "lib/fischer.ha"
import "lib/fischer_invariants.ha"
horizon 4

const A = 1.1
const B = 1
const C = 2

# FALSE, only in the corners |a1 - a2| > 1 of the parameter box.
property mutex: always not (P1.CS and P2.CS)
# WITNESSED: the same runs.
property both_in: reachable P1.CS and P2.CS
# TRUE still: the last writer enters CS by A + B = 2.1.
property progress: eventually (P1.CS or P2.CS) within 2.15
