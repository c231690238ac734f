# Verification task: Fischer's protocol with A < B (mutual exclusion holds).
#
# A = 0.9 (longest write delay), B = 1 (wait before the check), C = 2 (critical section).
# By hand: both processes find id == 0 at t = 0 (the simulator's order lets a process with
# a_i = 0 write before the other reads; the checker also considers the other order). The
# first writer checks at a_first + B > A >= a_last, after the last write, so it sees the other
# id and retries; the last writer sees its own id and enters CS at a_last + B <= A + B = 1.9.
# It leaves at a_last + B + C >= 3, setting id := 0; the loser then requests again and enters
# CS at a_last + 3 + a_loser + B >= 4, after the winner left.  Up to t = 4: at most 9 jumps.
system Fischer
import "lib/fischer.ha"
import "lib/fischer_invariants.ha"
horizon 4

const A = 0.9
const B = 1
const C = 2

# TRUE: the textbook condition A < B.
property mutex: always not (P1.CS and P2.CS)
# TRUE: the last writer enters CS by max(a1, a2) + B <= 1.9.
property progress: eventually (P1.CS or P2.CS) within 1.95
# FALSE, only on the band max(a1, a2) > 0.85 at the edge of the parameter box.
property progress_tightened: eventually (P1.CS or P2.CS) within 1.85
# WITNESSED: P2 wins when it writes last (a2 > a1), e.g. the nominal run: CS at t = 1.6.
property p2_enters: reachable P2.CS within 3
# UNREACHABLE: mutual exclusion.
property both_in: reachable P1.CS and P2.CS
