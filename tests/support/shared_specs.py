"""Spec texts that several test files check, each file with properties of its own."""

from __future__ import annotations

# the thermostat from uncertain starts: x0 in [19.5, 20.5], k in [0.09, 0.11]; it cools from x0
# to 18 (x = x0 e^{-k t}), then heats to 22 (x = 30 - (30 - 18) e^{-k t}), cools to 18, ...
THERMOSTAT_SETS = """system Thermostat
horizon 12
param k = 0.1 in [0.09, 0.11]
var x = 20 in [19.5, 20.5]
automaton Heater {
  initial mode Off { flow { x' = -k * x }; jump On when x <= 18 }
  mode On { flow { x' = k * (30 - x) }; jump Off when x >= 22 }
}
"""
