# Ideal wheels: each wheel turns exactly at its commanded rim speed.
import "kinematics.ha"

let v1 = u1
let v2 = u2
