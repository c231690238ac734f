"""Small hybrid systems whose truth is known exactly, for the soundness fuzzer (issue 11).

Each family draws its constants (rates, thresholds, offsets, horizons, margins) from a seeded
``random.Random`` and returns an ``Instance``: the spec text, the truth of every property, and the
jumps the nominal run must take. The truth is computed here from closed forms with the math
module (x = c t, x = v0 t + g t^2 / 2, x = X e^(-k t), x = r sin t, ...), never with hybridlang's
simulator. Every tightened bound is at least ``MIN_MARGIN`` (relative) away from the true
extremum, event time or reachability instant, so the truth is unambiguous, and the constants are
short decimals so that the spec's exact rationals and the float arithmetic here agree far
below that margin.

Property names are structural: the same name has the same role in every instance of a family
(``reach_late``: the event is reachable by a bound just past its instant, ``reach_early``: not
by a bound just short of it, ``max_above`` / ``max_below``: a bound just above / below the true
maximum, ...), so that known wrong verdicts can be listed by family, method and property.

Truths: ``proved`` / ``violated`` for ``always`` and ``eventually``, ``witnessed`` /
``unreachable`` for ``reachable``. The runs are deterministic except where two jumps are enabled
at once (family ``priority``); there only properties whose truth is the same for either jump
are stated. No property is stated about a mode that a zero-time chain only passes through.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

SIM_RTOL = 1e-9  # the simulator's default relative tolerance (hybridlang.sim.options)
MIN_MARGIN = 1e-6  # relative distance between a tightened bound and the truth, at least


@dataclass(frozen=True)
class Instance:
    family: str
    index: int
    variant: str
    text: str
    truth: dict[str, str]  # property -> proved / violated / witnessed / unreachable
    events: tuple[tuple[float, str, str, str], ...]  # the nominal run's jumps (time, automaton, from, to)
    horizon: float
    # properties that hold up to their bound but not for all time: a "proved, all time" claim is wrong
    not_forever: frozenset[str] = field(default_factory=frozenset)
    point_events: bool = False  # the jumps happen at an isolated instant, a touch or a narrow window
    # property -> the earliest instant at which any run makes it hold: a witness must not be earlier
    earliest: dict[str, float] = field(default_factory=dict)
    # the integration error's share of a jump instant's tolerance, in seconds. A plain crossing is
    # located exactly on the computed state, and that state is exact to the integrator's relative
    # tolerance: the instant is off by about rtol |x| / |x'| at the crossing (docs/language.md,
    # "Instants"). 0 for clocks, constant rates and polynomial flows, whose states are exact.
    instant_slack: float = 0.0
    # initial sets tied to initial modes: the mode of C a run starts in -> the interval x starts in
    mode_sets: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def id(self) -> str:
        return f"{self.family}-{self.index}-{self.variant}"


def num(value: float) -> str:
    """A literal for ``value`` that reads back as the same double (and so, exactly, as a rational
    within 1e-16 relative of the value used for the truth)."""
    text = repr(float(value))
    if text.startswith("-"):
        return f"({text})"
    return text


def _margin(rng: random.Random) -> float:
    """A relative margin, log-uniform in [1e-5, 1e-2] (always >= MIN_MARGIN)."""
    return max(MIN_MARGIN, 10 ** rng.uniform(-5, -2))


def _short(rng: random.Random, lo: float, hi: float, digits: int = 2) -> float:
    return round(rng.uniform(lo, hi), digits)


@dataclass
class _Props:
    """An instance's properties in the order the spec states them: each line with its truth."""

    lines: list[str] = field(default_factory=list)
    truth: dict[str, str] = field(default_factory=dict)

    def add(self, name: str, claim: str, truth: str) -> None:
        self.lines.append(f"property {name}: {claim}")
        self.truth[name] = truth

    def event(self, target: str, d: float, early: float, late: float | None = None) -> None:
        """reach_late / reach_early around the first instant ``early`` at which a run enters
        ``target``, ev_late / ev_early around the instant ``late`` (default: the same) by which
        every run has."""
        late = early if late is None else late
        self.add("reach_late", f"reachable {target} within {num(early * (1 + d))}", "witnessed")
        self.add("reach_early", f"reachable {target} within {num(early * (1 - d))}", "unreachable")
        self.add("ev_late", f"eventually {target} within {num(late * (1 + d))}", "proved")
        self.add("ev_early", f"eventually {target} within {num(late * (1 - d))}", "violated")

    def tight(self, names: tuple[str, str], claim: str, proved: float, violated: float, suffix: str = "") -> None:
        """``always claim proved``, proved, and ``always claim violated``, violated."""
        self.add(names[0], f"always {claim} {num(proved)}{suffix}", "proved")
        self.add(names[1], f"always {claim} {num(violated)}{suffix}", "violated")

    def upper(self, expr: str, top: float, d: float, name: str = "max") -> None:
        """{name}_above / {name}_below: ``expr`` stays below ``top`` (1 + d), not below top (1 - d)."""
        self.tight((f"{name}_above", f"{name}_below"), f"{expr} <=", top * (1 + d), top * (1 - d))


def _spec(name: str, horizon: float, body: list[str]) -> str:
    return "\n".join([f"system {name}", f"horizon {num(horizon)}", *body]) + "\n"


def _automaton(*initial: str, modes: tuple[str, ...] = ("B",)) -> list[str]:
    """automaton C: the initial mode A with the lines ``initial`` (flow, invariant, jumps), then the
    empty ``modes``."""
    return [
        "automaton C {",
        "  initial mode A {",
        *(f"    {line}" for line in initial),
        "  }",
        *(f"  mode {m} {{ }}" for m in modes),
        "}",
    ]


def _one_jump(
    family: str,
    index: int,
    variant: str,
    text: str,
    props: _Props,
    horizon: float,
    t: float,
    *,
    to: str = "B",
    point_events: bool = False,
    earliest: float | None = None,
    instant_slack: float = 0.0,
) -> Instance:
    """An instance whose nominal run takes one jump, C: A -> ``to`` at ``t``; reach_late holds at
    ``earliest`` (default: t) at the soonest."""
    return Instance(
        family,
        index,
        variant,
        text,
        props.truth,
        ((t, "C", "A", to),),
        horizon,
        point_events=point_events,
        earliest={"reach_late": t if earliest is None else earliest},
        instant_slack=instant_slack,
    )


def _rate_to_b(rate: str, a: float) -> list[str]:
    """automaton C, a mode a line: A (x' = rate) jumps to the empty B when x >= a."""
    return ["automaton C {", f"  initial mode A {{ flow {{ x' = {rate} }}; jump B when x >= {num(a)} }}", "  mode B { }", "}"]


# ---------------------------------------------------------------- families


def clock_point(rng: random.Random, index: int) -> Instance:
    """x' = c from 0; a jump guarded by a condition that holds at one instant only, t* = a / c."""
    c = _short(rng, 0.5, 3)
    a = _short(rng, 0.5, 3)
    d = _margin(rng)
    variant = rng.choice(["and", "eq", "in"])
    guard = {"and": f"x >= {num(a)} and x <= {num(a)}", "eq": f"x == {num(a)}", "in": f"x in [{num(a)}, {num(a)}]"}[variant]
    t = a / c
    horizon = 2 * t
    props = _Props()
    props.event("C.B", d, t)
    props.upper("x", a, d)
    props.add("stays", "always C.A", "violated")
    text = _spec(
        "ClockPoint", horizon, ["var x = 0", *_automaton(f"flow {{ x' = {num(c)} }}", f"jump B when {guard}"), *props.lines]
    )
    return _one_jump("clock_point", index, variant, text, props, horizon, t, point_events=True)


def clock_set(rng: random.Random, index: int) -> Instance:
    """x' = c from x0 in [0, w]; jump when x >= a: the first run reaches it at (a - w) / c, the
    last at a / c."""
    c = _short(rng, 0.5, 3)
    a = _short(rng, 1, 3)
    w = _short(rng, 0.1, 0.9 * a)
    d = _margin(rng)
    early, late = (a - w) / c, a / c
    horizon = 2 * late
    variant = rng.choice(["set", "inv"])  # inv: the mode's invariant x <= a ends where the guard starts
    invariant = [f"invariant x <= {num(a)}"] if variant == "inv" else []
    props = _Props()
    props.event("C.B", d, early, late)
    props.upper("x", a, d)
    # early_x: before the first jump, x <= w + c t <= w + c * early (1 - d): proved with margin
    props.add("early_x", f"always x <= {num((w + c * early * (1 - d)) * (1 + d))} within {num(early * (1 - d))}", "proved")
    automaton = _automaton(f"flow {{ x' = {num(c)} }}", *invariant, f"jump B when x >= {num(a)}")
    text = _spec("ClockSet", horizon, [f"var x = 0 in [0, {num(w)}]", *automaton, *props.lines])
    return _one_jump("clock_set", index, variant, text, props, horizon, late, earliest=early)


def chain(rng: random.Random, index: int) -> Instance:
    """The integrator chain x' = v, v' = g from x = 0, v = v0: x = v0 t + g t^2 / 2; a jump when
    x reaches a (crossed, or as a point guard), at t* = (sqrt(v0^2 + 2 g a) - v0) / g."""
    g = _short(rng, 0.2, 2)
    v0 = _short(rng, 0, 2)
    a = _short(rng, 0.5, 3)
    d = _margin(rng)
    variant = rng.choice(["cross", "point"])
    guard = f"x >= {num(a)}" if variant == "cross" else f"x >= {num(a)} and x <= {num(a)}"
    t = (math.sqrt(v0 * v0 + 2 * g * a) - v0) / g
    horizon = 2 * t
    vmax = v0 + g * t
    props = _Props()
    props.event("C.B", d, t)
    props.upper("x", a, d)
    props.upper("v", vmax, d, "v")
    automaton = _automaton(f"flow {{ x' = v; v' = {num(g)} }}", f"jump B when {guard}")
    text = _spec("Chain", horizon, ["var x = 0", f"var v = {num(v0)}", *automaton, *props.lines])
    return _one_jump("chain", index, variant, text, props, horizon, t, point_events=variant == "point")


def touch(rng: random.Random, index: int) -> Instance:
    """x' = v, v' = -g from x = 0, v = w: x = w t - g t^2 / 2 touches its apex w^2 / (2 g) at
    t = w / g without crossing it. Variants: a guard at the apex (taken at the touch), a guard
    just above it (never taken), a guard on time alone that holds at t = s only
    (2 s time - time^2 >= s^2)."""
    g = rng.choice([0.5, 1.0, 2.0])
    w = rng.choice([0.5, 1.0, 1.5, 2.0])
    d = _margin(rng)
    apex, ta = w * w / (2 * g), w / g
    variant = rng.choice(["touch", "miss", "time"])
    props = _Props()
    if variant == "touch":
        jump = f"jump B when x >= {num(apex)}"
        horizon = 2 * ta
        props.event("C.B", d, ta)
        props.upper("x", apex, d)
        props.add("stays", "always C.A", "violated")
        events: tuple[tuple[float, str, str, str], ...] = ((ta, "C", "A", "B"),)
    elif variant == "miss":
        e = _margin(rng)
        jump = f"jump B when x >= {num(apex * (1 + e))}"
        horizon = 2 * ta
        props.add("reach", "reachable C.B", "unreachable")
        props.add("stays", "always C.A", "proved")
        props.upper("x", apex, d)
        events = ()
    else:
        s = round(rng.uniform(0.2, 0.9) * ta, 3)  # before the apex: x still rises at the touch
        # (the literals are exactly 2 s and s^2: s has 3 decimals, s^2 6; a float product would
        # round s^2 up or down and the guard would never hold, or hold on an interval)
        jump = f"jump B when {num(round(2 * s, 3))} * time - time^2 >= {num(round(s * s, 6))}"
        horizon = 2 * s
        xs = w * s - g * s * s / 2  # frozen from t = s on; x rises before
        props.event("C.B", d, s)
        props.add("stays", "always C.A", "violated")
        props.upper("x", xs, d)
        events = ((s, "C", "A", "B"),)
    body = ["var x = 0", f"var v = {num(w)}", *_automaton(f"flow {{ x' = v; v' = {num(-g)} }}", jump), *props.lines]
    return Instance(
        "touch",
        index,
        variant,
        _spec("Touch", horizon, body),
        props.truth,
        events,
        horizon,
        point_events=True,
        earliest=({"reach_late": ta} if variant == "touch" else {"reach_late": s} if variant == "time" else {}),
    )


def decay(rng: random.Random, index: int) -> Instance:
    """x' = -k x from X: x = X e^(-k t); a jump when x falls to a = f X, at t* = ln(1 / f) / k
    (f = 1/2: t* = ln 2 / k). Guards: crossed (x <= a) or an equality (x == a)."""
    k = _short(rng, 0.2, 2)
    X = _short(rng, 1, 5)
    f = rng.choice([0.5, 0.5, 0.25, 0.8])
    a = X * f  # exact: X has two decimals, f is a power of 2 or 0.8 (checked below)
    a = round(a, 4)
    d = _margin(rng)
    variant = rng.choice(["cross", "eq"])
    guard = f"x <= {num(a)}" if variant == "cross" else f"x == {num(a)}"
    t = math.log(X / a) / k
    horizon = 2 * t
    props = _Props()
    props.event("C.B", d, t)
    props.tight(("min_below", "min_above"), "x >=", a * (1 - d), a * (1 + d))
    text = _spec(
        "Decay",
        horizon,
        [f"var x = {num(X)}", *_automaton(f"flow {{ x' = {num(-k)} * x }}", f"jump B when {guard}"), *props.lines],
    )
    # the state is exact to rtol relative, the slope at the crossing is k a: the instant is exact to
    # about rtol / k (10x for the global error the step control lets accumulate)
    slack = 10 * SIM_RTOL / k
    return _one_jump("decay", index, variant, text, props, horizon, t, point_events=variant == "eq", instant_slack=slack)


def harmonic(rng: random.Random, index: int) -> Instance:
    """x' = y, y' = -x from (0, r): x = r sin t, y = r cos t. Variants: no jump (the extrema of
    r sin over [0, H]), and a narrow window: a jump when x >= r (1 - eps), at t1 = asin(1 - eps)
    (the window is 2 acos(1 - eps) wide)."""
    r = _short(rng, 0.5, 3)
    d = _margin(rng)
    variant = rng.choice(["free", "window"])
    if variant == "free":
        horizon = _short(rng, 2, 7)
        smax = 1.0 if horizon >= math.pi / 2 else math.sin(horizon)
        smin = -1.0 if horizon >= 3 * math.pi / 2 else min(0.0, math.sin(horizon))
        props = _Props()
        props.upper("x", r * smax, d)
        props.add("energy_above", f"always x^2 + y^2 <= {num(r * r * (1 + d))}", "proved")
        props.add("energy_below", f"always x^2 + y^2 >= {num(r * r * (1 - d))}", "proved")
        if smin < 0:
            props.tight(("min_below", "min_above"), "x >=", r * smin * (1 + d), r * smin * (1 - d))
        body = ["var x = 0", f"var y = {num(r)}", *_automaton("flow { x' = y; y' = -x }", modes=()), *props.lines]
        return Instance("harmonic", index, variant, _spec("Harmonic", horizon, body), props.truth, (), horizon)
    eps = 10 ** rng.uniform(-4, -2)
    level = round(r * (1 - eps), 6)
    t1 = math.asin(level / r)
    horizon = 3.0
    props = _Props()
    props.event("C.B", d, t1)
    props.upper("x", level, d)
    body = [
        "var x = 0",
        f"var y = {num(r)}",
        *_automaton("flow { x' = y; y' = -x }", f"jump B when x >= {num(level)}"),
        *props.lines,
    ]
    return _one_jump("harmonic", index, variant, _spec("Harmonic", horizon, body), props, horizon, t1, point_events=True)


def not_at_rest(rng: random.Random, index: int) -> Instance:
    """Flows that are 0 at the start but depend on time: the system is NOT at rest.
    x' = max(0, time - s) (also written with min, through a let), x = (t - s)^2 / 2 after s;
    x' = if time >= s then q else 0, x = q (t - s) after s."""
    s = _short(rng, 0.5, 3)
    d = _margin(rng)
    variant = rng.choice(["max", "min", "let", "if", "switch", "self", "chain", "after_jump"])
    extra: list[str] = []
    if variant in ("if", "switch", "self"):
        q = _short(rng, 0.5, 2)
        rate = f"if time >= {num(s)} then {num(q)} else 0"
        if variant == "switch":  # another automaton switches on at t = s; the flow reads its mode
            rate = f"if Sw.On then {num(q)} else 0"
            extra = ["automaton Sw {", f"  initial mode Off {{ jump On when time >= {num(s)} }}", "  mode On { }", "}"]

        def x_at(t):
            return max(0.0, q * (t - s))

        t_one = s + 1 / q
    elif variant == "chain":  # y' = max(0, time - s), x' = y: x = (t - s)^3 / 6
        rate = "y"

        def x_at(t):
            return max(0.0, t - s) ** 3 / 6

        t_one = s + 6 ** (1 / 3)
    else:
        rate = {
            "max": f"max(0, time - {num(s)})",
            "min": f"-min(0, {num(s)} - time)",
            "let": "r",
            "after_jump": f"max(0, time - {num(s)})",
        }[variant]

        def x_at(t):
            return max(0.0, t - s) ** 2 / 2

        t_one = s + math.sqrt(2)
    horizon = t_one + 1.5
    xh = x_at(horizon)
    body = ["var x = 0"]
    if variant == "let":
        body.append(f"let r = max(0, time - {num(s)})")
    if variant == "self":  # no flow until a jump on time alone
        automaton = [
            "automaton C {",
            f"  initial mode A {{ jump B when time >= {num(s)} }}",
            f"  mode B {{ flow {{ x' = {num(q)} }} }}",
            "}",
        ]
    elif variant == "chain":
        body.append("var y = 0")
        automaton = _automaton(f"flow {{ y' = max(0, time - {num(s)}); x' = y }}", modes=())
    elif variant == "after_jump":  # a clock runs out at p < s; in B the flow is 0 at the jump, then grows
        p = round(s * rng.uniform(0.2, 0.8), 3)
        body.append(f"var u = {num(p)}")
        automaton = [
            "automaton C {",
            "  initial mode A { flow { u' = -1 }; jump B when u <= 0 }",
            f"  mode B {{ flow {{ x' = {rate} }} }}",
            "}",
        ]
    else:
        automaton = _automaton(f"flow {{ x' = {rate} }}", modes=())
    props = _Props()
    props.add("tiny_within", "always x <= 0.1 within " + num(horizon), "violated")
    props.add("tiny", "always x <= 0.1", "violated")
    props.add("reach_one", "reachable x >= 1", "witnessed")
    props.add("reach_late", f"reachable x >= 1 within {num(t_one * (1 + d))}", "witnessed")
    props.add("reach_early", f"reachable x >= 1 within {num(t_one * (1 - d))}", "unreachable")
    props.add("zero_before", f"always x <= 0 within {num(s * (1 - d))}", "proved")
    props.upper("x", xh, d, "top")
    body += extra + automaton + props.lines
    events = {"switch": ((s, "Sw", "Off", "On"),), "self": ((s, "C", "A", "B"),)}.get(variant, ())
    if variant == "after_jump":
        events = ((p, "C", "A", "B"),)
    return Instance(
        "not_at_rest",
        index,
        variant,
        _spec("NotAtRest", horizon, body),
        props.truth,
        events,
        horizon,
        not_forever=frozenset({"zero_before", "top_above"}),
        earliest={"reach_late": t_one, "reach_one": t_one},
    )


def zero_chain(rng: random.Random, index: int) -> Instance:
    """x' = c; at t* = a / c a zero-time chain A -> B (y := 1) -> E (x := 0) -> D (z := 2)."""
    c = _short(rng, 0.5, 3)
    a = _short(rng, 0.5, 3)
    d = _margin(rng)
    t = a / c
    horizon = 2 * t
    props = _Props()
    props.event("C.D", d, t)
    props.add("max_above", f"always x <= {num(a * (1 + d))}", "proved")
    props.add("z_before", f"always z <= 1 within {num(t * (1 - d))}", "proved")
    props.add("z_after", "always z <= 1", "violated")
    props.add("final", "always C.D implies (x <= 0 and y >= 1 and z >= 2)", "proved")
    text = _spec(
        "ZeroChain",
        horizon,
        [
            "var x = 0",
            "var y = 0",
            "var z = 0",
            "automaton C {",
            f"  initial mode A {{ flow {{ x' = {num(c)} }}; jump B when x >= {num(a)} do {{ y := 1 }} }}",
            "  mode B { jump E when y >= 1 do { x := 0 } }",
            "  mode E { jump D when x <= 0 do { z := 2 } }",
            "  mode D { }",
            "}",
            *props.lines,
        ],
    )
    events = ((t, "C", "A", "B"), (t, "C", "B", "E"), (t, "C", "E", "D"))
    return Instance("zero_chain", index, "chain", text, props.truth, events, horizon, earliest={"reach_late": t})


def priority(rng: random.Random, index: int) -> Instance:
    """x' = c; two jumps enabled at the same instant t* = a / c (the same guard, or x >= a and
    time >= a / c). The simulator takes the first declared; the checker considers both; the
    properties are true or false for either choice."""
    c = _short(rng, 0.5, 3)
    a = _short(rng, 0.5, 3)
    d = _margin(rng)
    t = a / c
    horizon = 2 * t
    variant = rng.choice(["same", "time", "time-first"])
    jb = f"jump B when x >= {num(a)}"
    je = f"jump E when {'x >= ' + num(a) if variant == 'same' else 'time >= ' + num(a) + ' / ' + num(c)}"
    jumps = [je, jb] if variant == "time-first" else [jb, je]
    first = "E" if variant == "time-first" else "B"
    props = _Props()
    props.event("C.B or C.E", d, t)
    props.upper("x", a, d)
    props.add("stays", "always C.A", "violated")
    text = _spec(
        "Priority", horizon, ["var x = 0", *_automaton(f"flow {{ x' = {num(c)} }}", *jumps, modes=("B", "E")), *props.lines]
    )
    return _one_jump("priority", index, variant, text, props, horizon, t, to=first)


def reset_onto(rng: random.Random, index: int) -> Instance:
    """x' = c; at t* = a / c the jump A -> B resets y to b + delta, and B (y' = -1) is left by
    y <= b (also written y == b): with delta = 0 the reset lands exactly on the guard and the jump
    B -> D follows at t*; else at t* + delta."""
    c = _short(rng, 0.5, 3)
    a = _short(rng, 0.5, 3)
    b = _short(rng, 0.5, 2)
    d = _margin(rng)
    variant = rng.choice(["onto", "onto-eq", "near"])
    delta = _short(rng, 0.05, 0.5) if variant == "near" else 0.0
    t = a / c
    te = t + delta
    guard = f"y == {num(b)}" if variant == "onto-eq" else f"y <= {num(b)}"
    reset = num(b) if delta == 0 else f"{num(b)} + {num(delta)}"
    horizon = 2 * te
    props = _Props()
    props.event("C.D", d, te)
    props.tight(("y_floor", "y_floor_tight"), "y >=", b * (1 - d), b * (1 + d))
    props.add("x_top", f"always x <= {num(a * (1 + d))}", "proved")
    text = _spec(
        "ResetOnto",
        horizon,
        [
            "var x = 0",
            f"var y = {num(b + 1)}",
            "automaton C {",
            f"  initial mode A {{ flow {{ x' = {num(c)} }}; jump B when x >= {num(a)} do {{ y := {reset} }} }}",
            f"  mode B {{ flow {{ y' = -1 }}; jump D when {guard} }}",
            "  mode D { }",
            "}",
            *props.lines,
        ],
    )
    events = ((t, "C", "A", "B"), (te, "C", "B", "D"))
    return Instance(
        "reset_onto",
        index,
        variant,
        text,
        props.truth,
        events,
        horizon,
        point_events=variant == "onto-eq",
        earliest={"reach_late": te},
    )


def sawtooth(rng: random.Random, index: int) -> Instance:
    """x' = c with a self-loop x >= a (or x == a) resetting x := 0 and counting n := n + 1: the
    k-th jump at T_k = k a / c."""
    c = _short(rng, 0.5, 3)
    a = _short(rng, 0.5, 2)
    d = _margin(rng)
    k = rng.randint(2, 5)
    variant = rng.choice(["cross", "eq"])
    guard = f"x >= {num(a)}" if variant == "cross" else f"x == {num(a)}"
    period = a / c
    tk = k * period
    horizon = (k + 0.5) * period
    props = _Props()
    props.event(f"n >= {k}", d, tk)
    props.upper("x", a, d)
    props.add("count_max", f"always n <= {k}", "proved")
    props.add("count_below", f"always n <= {k - 1}", "violated")
    text = _spec(
        "Sawtooth",
        horizon,
        [
            "var x = 0",
            "var n = 0",
            "automaton C {",
            f"  initial mode A {{ flow {{ x' = {num(c)} }}; jump A when {guard} do {{ x := 0; n := n + 1 }} }}",
            "}",
            *props.lines,
        ],
    )
    events = tuple((i * period, "C", "A", "A") for i in range(1, k + 1))
    return Instance(
        "sawtooth",
        index,
        variant,
        text,
        props.truth,
        events,
        horizon,
        not_forever=frozenset({"count_max"}),
        earliest={"reach_late": tk},
    )


def bounce(rng: random.Random, index: int) -> Instance:
    """A ball h' = v, v' = -g from h = 0, v = w, bouncing (v := -e v, n := n + 1) at h <= 0 and
    v < 0: the k-th bounce at T_k = (2 w / g)(1 + e + ... + e^(k-1)); the apexes are
    (w e^j)^2 / (2 g)."""
    g = rng.choice([1.0, 2.0, 9.81])
    w = _short(rng, 1, 4, 1)
    e = rng.choice([0.5, 0.75, 0.8])
    d = _margin(rng)
    k = rng.randint(1, 3)
    variant = rng.choice([f"e{e}", "param"])
    e2 = e + 0.1 if variant == "param" else e  # param: e in [e, e + 0.1]; the lowest e bounces first

    def bounce_times(r):
        return [2 * w / g * sum(r**j for j in range(i)) for i in range(1, k + 2)]

    times, times2 = bounce_times(e), bounce_times(e2)
    tk, tk2 = times[k - 1], times2[k - 1]
    horizon = (times2[k - 1] + times[k]) / 2  # after the k-th bounce of every run, before any (k+1)-th
    if not times2[k - 1] < times[k]:
        horizon = times[k] * (1 - 1e-3)
    apex1, apex2 = w * w / (2 * g), (w * e2) ** 2 / (2 * g)
    restitution = num(-e) if variant != "param" else "(-r)"
    props = _Props()
    props.event(f"n >= {k}", d, tk, tk2)
    props.upper("h", apex1, d)
    props.add("second_above", f"always n >= 1 implies h <= {num(apex2 * (1 + d))}", "proved")
    props.add("floor", f"always h >= {num(-apex1 * d)}", "proved")
    if k >= 2:
        props.add("second_below", f"always n >= 1 implies h <= {num(apex2 * (1 - d))}", "violated")
    text = _spec(
        "Bounce",
        horizon,
        [
            *([f"param r = {num(e)} in [{num(e)}, {num(e2)}]"] if variant == "param" else []),
            "var h = 0",
            f"var v = {num(w)}",
            "var n = 0",
            "automaton B {",
            f"  initial mode Fly {{ flow {{ h' = v; v' = {num(-g)} }}; jump Fly when h <= 0 and v < 0 do {{ v := {restitution} * v; n := n + 1 }} }}",
            "}",
            *props.lines,
        ],
    )
    events = tuple((t, "B", "Fly", "Fly") for t in times[:k])  # the nominal run: r = e
    return Instance("bounce", index, variant, text, props.truth, events, horizon, earliest={"reach_late": tk})


def param_rate(rng: random.Random, index: int) -> Instance:
    """x' = k with the parameter k in [k1, k2]; a jump when x >= a: the first run at a / k2, the
    last at a / k1; before a / k2, x <= k2 t."""
    k1 = _short(rng, 0.5, 2)
    k2 = round(k1 + _short(rng, 0.1, 1), 2)
    a = _short(rng, 1, 3)
    d = _margin(rng)
    early, late = a / k2, a / k1
    tx = early / 2
    horizon = 2 * late
    props = _Props()
    props.event("C.B", d, early, late)
    props.add("max_above", f"always x <= {num(a * (1 + d))}", "proved")
    props.tight(("x_top", "x_top_below"), "x <=", k2 * tx * (1 + d), k2 * tx * (1 - d), f" within {num(tx)}")
    # x_low: the slowest run has x = k1 tx at t = tx (witnessed)
    props.add("x_low", f"reachable x <= {num(k1 * tx * (1 + d))} and time >= {num(tx)}", "witnessed")
    text = _spec(
        "ParamRate",
        horizon,
        [
            f"param k = {num(k1)} in [{num(k1)}, {num(k2)}]",
            "var x = 0",
            *_rate_to_b("k", a),
            *props.lines,
        ],
    )
    return _one_jump("param_rate", index, "param", text, props, horizon, late, earliest=early)


def follower(rng: random.Random, index: int) -> Instance:
    """A network: Leader x' = c jumps at t* = a / c; Follower reacts in the same instant through a
    mode test (y := x), then y' = 1: y = a + (t - t*) afterwards."""
    c = _short(rng, 0.5, 3)
    a = _short(rng, 0.5, 3)
    d = _margin(rng)
    t = a / c
    horizon = 2 * t
    ytop = a + (horizon - t)
    props = _Props()
    props.event("Follower.F2", d, t)
    props.add("y_from", f"always Follower.F2 implies y >= {num(a * (1 - d))}", "proved")
    props.tight(("y_top", "y_top_below"), "y <=", ytop * (1 + d), ytop * (1 - d))
    # no property "always Leader.L1 or Follower.F2": F2 follows L2 in the same instant; a
    # zero-time state (L2, F1) in between is not a state at a time of its own, but a checker may
    # count it, so no truth is stated for it
    text = _spec(
        "Follower",
        horizon,
        [
            "var x = 0",
            "var y = 0",
            "automaton Leader {",
            f"  initial mode L1 {{ flow {{ x' = {num(c)} }}; jump L2 when x >= {num(a)} }}",
            "  mode L2 { }",
            "}",
            "automaton Follower {",
            "  initial mode F1 { jump F2 when Leader.L2 do { y := x } }",
            "  mode F2 { flow { y' = 1 } }",
            "}",
            *props.lines,
        ],
    )
    events = ((t, "Leader", "L1", "L2"), (t, "Follower", "F1", "F2"))
    return Instance("follower", index, "net", text, props.truth, events, horizon, earliest={"reach_late": t})


def sync(rng: random.Random, index: int) -> Instance:
    """Jumps on a shared label: A (x' = c) is ready at x >= a, t* = a / c; B (z' = 1 from z0 in
    [0, w]) is ready earlier, at z >= b (b < t*), and waits: both jump together at t*, z := 0
    (variant ``three``: a third automaton E, ready at time >= s < t*, waits too). z peaks at
    w + t* in B.W, above b: the part's own guard held long before. B never leaves W while A is in
    W; read as local jumps, B would jump alone at b - z0 and keep z <= b."""
    c = _short(rng, 0.5, 3)
    a = _short(rng, 1, 3)
    t = a / c
    b = _short(rng, 0.2 * t, 0.6 * t)
    w = _short(rng, 0.05, 0.9 * b)
    d = _margin(rng)
    variant = rng.choice(["two", "three"])
    horizon = 2 * t
    props = _Props()
    props.event("A.D", d, t)
    props.upper("z", w + t, d, "z")
    props.upper("x", a, d)
    props.add("together", "always A.W implies B.W", "proved")
    props.add("b_waits", f"always B.W implies z <= {num(b * (1 + d))}", "violated")
    third = []
    events = [(t, "A", "W", "D"), (t, "B", "W", "D")]
    if variant == "three":
        s_ready = _short(rng, 0.1 * t, 0.9 * t)
        third = ["automaton E {", f"  initial mode W {{ jump D on go when time >= {num(s_ready)} }}", "  mode D { }", "}"]
        props.add("e_waits", "always A.W implies E.W", "proved")
        events.append((t, "E", "W", "D"))
    text = _spec(
        "Sync",
        horizon,
        [
            "var x = 0",
            f"var z = 0 in [0, {num(w)}]",
            "automaton A {",
            f"  initial mode W {{ flow {{ x' = {num(c)} }}; jump D on go when x >= {num(a)} }}",
            "  mode D { }",
            "}",
            "automaton B {",
            f"  initial mode W {{ flow {{ z' = 1 }}; jump D on go when z >= {num(b)} do {{ z := 0 }} }}",
            "  mode D { }",
            "}",
            *third,
            *props.lines,
        ],
    )
    return Instance("sync", index, variant, text, props.truth, tuple(events), horizon, earliest={"reach_late": t})


def scaled(rng: random.Random, index: int) -> Instance:
    """clock_set at other scales: x' = c 10^p from x0 in [0, w 10^q], jump when x >= a 10^q
    (p, q in -3..3): event times from 10^-6 to 10^6 times those of clock_set."""
    p = rng.randint(-3, 3)
    q = rng.randint(-3, 3)
    c = _short(rng, 0.5, 3) * 10**p
    a0 = _short(rng, 1, 3)
    a, w = a0 * 10**q, _short(rng, 0.1, 0.9 * a0) * 10**q
    c, a, w = float(f"{c:.3g}"), float(f"{a:.3g}"), float(f"{w:.3g}")
    d = _margin(rng)
    early, late = (a - w) / c, a / c
    horizon = 2 * late
    props = _Props()
    props.event("C.B", d, early, late)
    props.upper("x", a, d)
    text = _spec("Scaled", horizon, [f"var x = 0 in [0, {num(w)}]", *_rate_to_b(num(c), a), *props.lines])
    return _one_jump("scaled", index, f"p{p}q{q}", text, props, horizon, late, earliest=early)


def at_zero(rng: random.Random, index: int) -> Instance:
    """Guards that already hold at t = 0: x' = c from x0 in [a - w, a + w], jump when x >= a. The
    runs from x0 >= a jump at t = 0 (urgent), the lowest at w / c; x is frozen in B, so
    max x = a + w. Bounds `within 0` are exercised."""
    c = _short(rng, 0.5, 3)
    a = _short(rng, 1, 3)
    w = _short(rng, 0.1, 0.9)
    d = _margin(rng)
    variant = rng.choice(["set", "point"])
    if variant == "point":  # x0 = a exactly: every run jumps at t = 0
        init, late, top = f"var x = {num(a)}", 0.0, a
    else:
        init, late, top = f"var x = {num(a)} in [{num(a - w)}, {num(a + w)}]", w / c, a + w
    horizon = 2 * max(late, 0.5)
    props = _Props()
    props.add("reach_zero", "reachable C.B within 0", "witnessed")
    props.upper("x", top, d)
    props.add("ev_late", f"eventually C.B within {num(late * (1 + d))}", "proved")
    if variant == "set":
        props.add("ev_early", f"eventually C.B within {num(late * (1 - d))}", "violated")
    else:
        props.add("x_zero", f"always x <= {num(a * (1 + d))} within 0", "proved")
    body = [init, *_rate_to_b(num(c), a), *props.lines]
    # the nominal run jumps at t = 0 in either variant (that of the set starts at its midpoint a)
    events = ((0.0, "C", "A", "B"),)
    return Instance(
        "at_zero", index, variant, _spec("AtZero", horizon, body), props.truth, events, horizon, earliest={"reach_zero": 0.0}
    )


# ---------------------------------------------------------------- issue 14's forms: every run, not one


def may_window(rng: random.Random, index: int) -> Instance:
    """x' = c from 0; a may-jump to B when x >= a, the invariant x <= b forcing it: runs enter B
    at any instant of [a / c, b / c] (the nominal run, earliest, at a / c) and keep x there."""
    c = _short(rng, 0.5, 3)
    a = _short(rng, 0.5, 2)
    b = round(a + _short(rng, 0.2, 1.5), 2)
    d = _margin(rng)
    early, late = a / c, b / c
    horizon = 2 * late
    props = _Props()
    props.event("C.B", d, early, late)
    props.upper("x", b, d)  # a run waits to x = b: max_below is violated only by waiting runs
    props.add("leaves_at_a", f"always (C.B implies x >= {num(a * (1 - d))})", "proved")
    props.add("leaves_at_a_tight", f"always (C.B implies x >= {num(a * (1 + d))})", "violated")
    variant = rng.choice(["guard", "guard_and_bound"])
    guard = f"x >= {num(a)}" if variant == "guard" else f"x >= {num(a)} and x <= {num(b * (1 + 1e-3))}"
    automaton = [
        "automaton C {",
        f"  initial mode A {{ flow {{ x' = {num(c)} }}; invariant x <= {num(b)}; jump B may when {guard} }}",
        "  mode B { }",
        "}",
    ]
    text = _spec("MayWindow", horizon, ["var x = 0", *automaton, *props.lines])
    return _one_jump("may_window", index, variant, text, props, horizon, early)


def input_rate(rng: random.Random, index: int) -> Instance:
    """x' = w with the input w in [w1, w2] (w1 > 0); a jump when x >= a: runs arrive between
    a / w2 and a / w1, the nominal run (w at its midpoint) at a / wm; in B x stays a."""
    w1 = _short(rng, 0.5, 2)
    w2 = round(w1 + _short(rng, 0.1, 1), 2)
    a = _short(rng, 1, 3)
    d = _margin(rng)
    wm = 0.5 * w1 + 0.5 * w2
    fast, mid, slow = a / w2, a / wm, a / w1
    horizon = 2 * slow
    props = _Props()
    props.add("reach_late", f"reachable C.B within {num(mid * (1 + d))}", "witnessed")
    props.add("reach_early", f"reachable C.B within {num(fast * (1 - d))}", "unreachable")
    props.add("ev_late", f"eventually C.B within {num(slow * (1 + d))}", "proved")
    props.add("ev_early", f"eventually C.B within {num(slow * (1 - d))}", "violated")
    props.upper("x", a, d)
    body = [f"input w in [{num(w1)}, {num(w2)}]", "var x = 0", *_rate_to_b("w", a), *props.lines]
    text = _spec("InputRate", horizon, body)
    inst = _one_jump("input_rate", index, "input", text, props, horizon, mid, earliest=fast)
    return inst


def any_reset(rng: random.Random, index: int) -> Instance:
    """x' = 1 from 0; at x >= a the jump sets y to any value of [y1, y2] (nominal: the midpoint),
    and y stays there."""
    a = _short(rng, 0.5, 2)
    y1 = _short(rng, -1, 1)
    y2 = round(y1 + _short(rng, 0.2, 1), 2)
    d = _margin(rng)
    mid = 0.5 * y1 + 0.5 * y2
    horizon = 2 * a
    props = _Props()
    props.event("C.B", d, a)
    # (in B only: before the jump y is 0, which may lie outside [y1, y2])
    props.add("y_top", f"always (C.B implies y <= {num(y2 + d * max(1.0, abs(y2)))})", "proved")
    props.add("y_top_below", f"always (C.B implies y <= {num(y2 - d * max(1.0, abs(y2)))})", "violated")
    props.add("y_bottom", f"always (C.B implies y >= {num(y1 - d * max(1.0, abs(y1)))})", "proved")
    # the midpoint run ends above mid (1 - d): a hit every run makes once in B
    props.add("y_mid", f"reachable C.B and y >= {num(mid - d * max(1.0, abs(mid)))}", "witnessed")
    automaton = [
        "automaton C {",
        f"  initial mode A {{ flow {{ x' = 1 }}; jump B when x >= {num(a)} do {{ y := any in [{num(y1)}, {num(y2)}] }} }}",
        "  mode B { flow { x' = 1 } }",
        "}",
    ]
    text = _spec("AnyReset", horizon, ["var x = 0", "var y = 0", *automaton, *props.lines])
    return _one_jump("any_reset", index, "any", text, props, horizon, a)


def entry_saw(rng: random.Random, index: int) -> Instance:
    """x' = c with a self-loop x >= a resetting x := 0: the run enters A at 0 (the start) and at
    k a / c; properties `after entering C.A` over a window T shorter than the period, where x
    runs from 0 to c T: always x <= c T (1 +- d), eventually x >= c T within T (1 +- d), reachable
    x >= c T (1 -+ d) within T. The eventually variant's observers jump at each entry + T."""
    c = _short(rng, 0.5, 3)
    a = _short(rng, 0.5, 2)
    d = _margin(rng)
    period = a / c
    T = round(rng.uniform(0.2, 0.8) * period, 3)
    k = rng.randint(2, 4)
    horizon = (k + 0.5) * period
    top = c * T
    variant = rng.choice(["always", "eventually", "reachable"])
    props = _Props()
    entering = "after entering C.A"
    earliest = {}
    if variant == "always":
        props.add("win_above", f"always x <= {num(top * (1 + d))} within {num(T)} {entering}", "proved")
        props.add("win_below", f"always x <= {num(top * (1 - d))} within {num(T)} {entering}", "violated")
    elif variant == "eventually":
        props.add("ev_late", f"eventually x >= {num(top)} within {num(T * (1 + d))} {entering}", "proved")
        props.add("ev_early", f"eventually x >= {num(top)} within {num(T * (1 - d))} {entering}", "violated")
    else:
        props.add("hit_low", f"reachable x >= {num(top * (1 - d))} within {num(T)} {entering}", "witnessed")
        props.add("hit_high", f"reachable x >= {num(top * (1 + d))} within {num(T)} {entering}", "unreachable")
        earliest["hit_low"] = top * (1 - d) / c
    text = _spec(
        "EntrySaw",
        horizon,
        [
            "var x = 0",
            "automaton C {",
            f"  initial mode A {{ flow {{ x' = {num(c)} }}; jump A when x >= {num(a)} do {{ x := 0 }} }}",
            "}",
            *props.lines,
        ],
    )
    entries = [i * period for i in range(k + 1)]
    events = [(t, 0, "C") for t in entries[1:]]
    if variant == "eventually":  # each observer clears its pending entry where x reaches c T
        events += [(t + T, 1 + j, name) for t in entries if t + T < horizon for j, name in enumerate(("ev_late", "ev_early"))]
    ordered = tuple(
        (t, who, "A" if who == "C" else "watch", "A" if who == "C" else "watch")
        for t, _, who in sorted(events)
        for who in [who if who == "C" else f"{who}_observer"]
    )
    return Instance("entry_saw", index, variant, text, props.truth, ordered, horizon, earliest=earliest)


def tied_starts(rng: random.Random, index: int) -> Instance:
    """Initial sets tied to initial modes: C starts in P (x' = c) from x0 in [0, w] or in Q
    (x' = -e) from x0 in [b, b + w], so x - c t = x0 <= w in P and x + e t = x0 >= b in Q; x is at
    most max(w + c H, b + w), at least min(0, b - e H). Untied (either set in either mode), the
    clocks of P and Q and both bounds would be false. Variants: one condition with ``or``, or one
    ``implies`` per mode."""
    c, e = _short(rng, 0.5, 2), _short(rng, 0.5, 2)
    w = _short(rng, 0.2, 1)
    b = _short(rng, w + 0.5, w + 3)
    horizon = _short(rng, 1, 2)
    d = _margin(rng)
    variant = rng.choice(["or", "implies"])
    if variant == "or":
        conditions = [f"initial C.P and x <= {num(w)} or C.Q and x >= {num(b)}"]
    else:
        conditions = [f"initial C.P implies x <= {num(w)}", f"initial C.Q implies x >= {num(b)}"]
    props = _Props()
    props.tight(("p_clock", "p_clock_tight"), f"C.P implies x - {num(c)} * time <=", w * (1 + d), w * (1 - d))
    props.tight(("q_clock", "q_clock_tight"), f"C.Q implies x + {num(e)} * time >=", b * (1 - d), b * (1 + d))
    top = max(w + c * horizon, b + w)
    props.upper("x", top, d)
    low = min(0.0, b - e * horizon)
    s = d * max(1.0, abs(low))
    props.tight(("min_below", "min_above"), "x >=", low - s, low + s)
    q_low = b - e * horizon  # Q's smallest x, at the horizon from x0 = b
    sq = d * max(1.0, abs(q_low))
    props.add("q_low", f"reachable C.Q and x <= {num(q_low + sq)}", "witnessed")
    props.add("q_lower", f"reachable C.Q and x <= {num(q_low - sq)}", "unreachable")
    automaton = [
        "automaton C {",
        f"  initial mode P {{ flow {{ x' = {num(c)} }} }}",
        f"  initial mode Q {{ flow {{ x' = {num(-e)} }} }}",
        "}",
    ]
    text = _spec("Tied", horizon, [f"var x = {num(w / 2)} in [0, {num(b + w)}]", *conditions, *automaton, *props.lines])
    return Instance(
        "tied_starts",
        index,
        variant,
        text,
        props.truth,
        (),
        horizon,
        not_forever=frozenset({"max_above", "min_below", "q_lower"}),
        earliest={"q_low": horizon - sq / e},
        mode_sets={"P": (0.0, w), "Q": (b, b + w)},
    )


def stl_decay(rng: random.Random, index: int) -> Instance:
    """x' = -k x from 1: x = e^(-k t), decreasing. Bounded temporal formulas whose truth follows
    from monotonicity: always [t1, t2] x <= e^(-k t1) (1 +- d) (its largest value is at t1),
    eventually [0, t2] x <= e^(-k t2) (1 +- d) (its least at t2), and the nested always [0, t1]
    eventually [0, w] x <= e^(-k w) (1 +- d) (the worst start is 0). The falsifier refutes the
    tight ones (violated, with an enclosure's evidence), reach may prove the loose ones on its
    flowpipe (check/formulas.py); induction and bmc must never say more than unknown."""
    k = _short(rng, 0.3, 2)
    t1 = _short(rng, 0.2, 1.5)
    t2 = round(t1 + _short(rng, 0.2, 1.5), 2)
    w = _short(rng, 0.2, 1.0)
    # (wider margins than the other families': the enclosure decides a formula on hulls of steps,
    # which separate a violation of 1e-3 relative, rarely one of 1e-5; these exercise the violated path)
    d = 10 ** rng.uniform(-3, -1)
    horizon = t2 + t1 + w
    variant = rng.choice(["always", "eventually", "nested"])
    props = _Props()
    if variant == "always":
        top = math.exp(-k * t1)
        claim = f"always [{num(t1)}, {num(t2)}] x <= "
    elif variant == "eventually":
        top = math.exp(-k * t2)
        claim = f"eventually [0, {num(t2)}] x <= "
    else:
        top = math.exp(-k * w)
        claim = f"always [0, {num(t1)}] eventually [0, {num(w)}] x <= "
    props.add("stl_loose", claim + num(top * (1 + d)), "proved")
    props.add("stl_tight", claim + num(top * (1 - d)), "violated")
    text = _spec("StlDecay", horizon, ["var x = 1", *_automaton(f"flow {{ x' = {num(-k)} * x }}", modes=()), *props.lines])
    return Instance("stl_decay", index, variant, text, props.truth, (), horizon)


FAMILIES = {
    "clock_point": clock_point,
    "clock_set": clock_set,
    "chain": chain,
    "touch": touch,
    "decay": decay,
    "harmonic": harmonic,
    "not_at_rest": not_at_rest,
    "zero_chain": zero_chain,
    "priority": priority,
    "reset_onto": reset_onto,
    "sawtooth": sawtooth,
    "bounce": bounce,
    "param_rate": param_rate,
    "follower": follower,
    "sync": sync,
    "scaled": scaled,
    "at_zero": at_zero,
    "may_window": may_window,
    "input_rate": input_rate,
    "any_reset": any_reset,
    "entry_saw": entry_saw,
    "stl_decay": stl_decay,
    "tied_starts": tied_starts,
}


def instance(family: str, index: int, seed: int = 0) -> Instance:
    rng = random.Random(f"soundness/{family}/{seed}/{index}")
    return FAMILIES[family](rng, index)


def instances(family: str, count: int, seed: int = 0) -> list[Instance]:
    return [instance(family, i, seed) for i in range(count)]


def wrong_verdicts(inst: Instance, results, model=None) -> dict[str, str]:
    """property -> 'gave X, truth Y' for each result that contradicts the truth (unknown is fine),
    for each all-time proof of a property that is true only up to its bound, and (given the
    model) for each counterexample or witness that is not evidence: a start outside the initial
    sets or parameter ranges, a failing instant after the property's bound, a hit before the
    earliest instant at which any run makes the property hold."""
    wrong = {}
    for r in results:
        truth = inst.truth.get(r.name)
        if truth is None:
            continue
        verdict = r.verdict.value
        if verdict != "unknown" and verdict != truth:
            wrong[r.name] = f"gave {verdict} by {r.method.value}, truth {truth}: {r.reason[:200]}"
        elif verdict == truth and r.name in inst.not_forever and r.bound.time is None:
            wrong[r.name] = f"gave {verdict} for all time by {r.method.value}, true only up to its bound: {r.reason[:200]}"
        elif verdict == truth and r.counterexample is not None and model is not None:
            bad = _not_evidence(inst, r, model)
            if bad:
                wrong[r.name] = f"gave {verdict} by {r.method.value} with a run that is not evidence: {bad}"
    return wrong


def _not_evidence(inst: Instance, r, model) -> str:
    cex = r.counterexample
    system = model.system
    for v in system.variables:
        x = cex.initial.get(v.name)
        if x is None:
            continue
        lo, hi = (v.initial_set.low.value, v.initial_set.high.value) if v.initial_set is not None else (v.nominal.value,) * 2
        if not lo - 1e-12 * max(1.0, abs(lo)) <= x <= hi + 1e-12 * max(1.0, abs(hi)):
            return f"{v.name} = {x!r} starts outside [{lo!r}, {hi!r}]"
    for p in system.parameters.values():
        x = cex.params.get(p.name)
        if x is None:
            continue
        lo, hi = (p.range.low.value, p.range.high.value) if p.range is not None else (p.nominal.value,) * 2
        if not lo - 1e-12 * max(1.0, abs(lo)) <= x <= hi + 1e-12 * max(1.0, abs(hi)):
            return f"parameter {p.name} = {x!r} outside [{lo!r}, {hi!r}]"
    if inst.mode_sets:  # the start must lie in the set of the mode it starts in
        if not cex.start_modes:
            return "the counterexample does not say which initial mode it starts in"
        lo, hi = inst.mode_sets[cex.start_modes[0]]
        x = cex.initial["x"]
        if not lo - 1e-12 * max(1.0, abs(lo)) <= x <= hi + 1e-12 * max(1.0, abs(hi)):
            return f"x = {x!r} starts in C.{cex.start_modes[0]} outside its set [{lo!r}, {hi!r}]"
    prop = next(p for p in system.properties if p.name == r.name)
    bound = prop.within.value if prop.within is not None else model.default_until()
    if cex.time > bound + 1e-9 * max(1.0, bound):
        return f"the run fails (hits) at t = {cex.time!r}, after the bound {bound!r}"
    first = inst.earliest.get(r.name)
    # (1e-7: at a touch the instant is ill-conditioned, a rounding error in x is sqrt(eps) in time)
    if first is not None and r.verdict.value == "witnessed" and cex.time < first - 1e-7 * max(1.0, first):
        return f"the witness hits at t = {cex.time!r}, but no run makes it hold before t = {first!r}"
    return ""
