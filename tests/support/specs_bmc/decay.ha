# x' = -x: its solution exp(-t) is no polynomial; method 2 must decline, never decide.
system Decay
horizon 2
var x = 1 in [0.9, 1.1]
automaton A { initial mode M { flow { x' = -x } } }
property positive: always x > 0
property small: always x <= 0.5
