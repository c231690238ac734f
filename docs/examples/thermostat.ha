# A thermostat: one automaton, one shared temperature.
system Thermostat
import "lib/heater.ha"
horizon 60

scenario cold { x = 17 }
scenario slow { k = 0.09 }

property comfortable: always x in [17, 23]
property warms: eventually x >= 18 within 30
property cool_down: reachable Heater.On within 30

invariant bounded: x >= 0 and x <= 40
