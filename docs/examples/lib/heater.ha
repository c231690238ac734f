# A heater that switches on below T_on and off above T_off.
# Declarations only: an imported file has no 'system' line.
const T_on = 18
const T_off = 22

param k = 0.1 in [0.09, 0.11]     # heat loss rate [1/min]
param power = 4                   # heating rate [degrees/min]

var x = 20 in [19.5, 20.5]        # room temperature [degrees]

let loss = k * x                  # heat lost to the outside (outside at 0 degrees)

automaton Heater {
  var u = 0                       # 1 while heating; owned by Heater

  initial mode Off {
    flow { x' = -loss }
    invariant x >= T_on
    jump On when x <= T_on do { u := 1 }
  }

  mode On {
    flow { x' = power - loss }
    invariant x <= T_off
    jump Off when x >= T_off do { u := 0 }
  }
}
