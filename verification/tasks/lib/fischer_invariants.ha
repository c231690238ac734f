# The textbook inductive invariant of Fischer's protocol (for the induction method), in the
# vocabulary of lib/fischer.ha. It is inductive exactly when A < B: a process in Wait that still
# owns id has waited at most as long as the other process has been in Req (x_i <= x_j), and that
# is at most A, so it cannot reach its check (x_i >= B) before the other one has written. With
# A >= B (fischer_broken.ha) the induction drops excl1 / excl2 and cannot prove mutual exclusion.
invariant clocks: x1 >= 0 and x2 >= 0
invariant owner1: P1.CS implies id == 1
invariant owner2: P2.CS implies id == 2
invariant req_bound1: P1.Req implies x1 <= A
invariant req_bound2: P2.Req implies x2 <= A
invariant order1: (P1.Wait and id == 1 and P2.Req) implies x1 <= x2
invariant order2: (P2.Wait and id == 2 and P1.Req) implies x2 <= x1
invariant excl1: P1.CS implies not P2.Req
invariant excl2: P2.CS implies not P1.Req
