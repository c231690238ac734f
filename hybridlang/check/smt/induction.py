"""Unbounded proofs by induction: ``always P`` (and ``reachable P`` as ``always not P``) for all time.

A candidate invariant I is a conjunction of *conjuncts*: the top-level conjuncts of P and of every
``invariant NAME: COND`` the spec states. I is an inductive invariant when, checked by z3 on exact
rationals,

1. **init**: every initial state (every value in the initial sets and parameter ranges, time 0,
   the initial modes) satisfies I;
2. **jumps**: for every combination of modes the jump graph can reach and every jump leaving it,
   a state satisfying I and the (closed) guard is mapped by the resets to a state satisfying I
   under the new modes;
3. **flows**: in every combination of modes, a flow that starts in I stays in I (below);

and then P follows from I in every combination of modes. Conjuncts that fail a check are dropped
and the checks are repeated until none fails (Houdini); the dropped ones are named in the reason.
By induction over the jumps of a run, every state of every run satisfies I, hence P. Nothing is
assumed of the run's length: the verdict holds for all time and any number of jumps.

Flows (differential induction). Along a flow the state stays in the closed *domain* R: the closure
of the modes' invariants and, since jumps are urgent, the closure of "no guard holds". Conjuncts
are established one after another (a differential cut): R grows by each established conjunct.
A conjunct C, in negation normal form over polynomial atoms ``p >= 0`` / ``p > 0``, is established
when each of its atoms, with ``p'`` its Lie derivative along the flow,

* keeps its sign along every flow: ``p' = q p`` exactly for a polynomial q (a Darboux
  polynomial, found by exact division; then p(t) = p(0) exp(integral of q)), or
* holds everywhere in R (``R -> p >= 0``), or
* never decreases in R (``R -> p' >= 0``), or
* strictly increases wherever it touches zero: ``R and C and p = 0 -> p' > 0`` for a closed atom,
  ``R and closure(C) and p = 0 -> p' > 0`` for a strict one.

Soundness: let t* be the first time the flow leaves C. Just before t* the atoms' truth values are
constant (the flow is analytic, so each p(x(t)) has isolated zeros or vanishes), so x(t*) satisfies
the closure of that assignment, and a strict atom of it that reached zero would have been negative
just before t* (p' > 0 there): x(t*) is in C. At x(t*) every true atom stays true for a while (by
continuity where p > 0, by p' > 0, monotonicity or the Darboux identity where p = 0, or
because R implies it), and C is
monotone in its atoms, so the flow is in C just after t*: a contradiction. Where a flow is only
piecewise polynomial (``abs``, ``min``, ``max``, ``if`` of the state), analyticity fails and only
conjuncts without strict atoms are established there.

Transcendental terms: ``sin(e)`` and ``cos(e)`` of a state expression e whose derivative is
polynomial are recast as two new states s, c with ``s' = c e'``, ``c' = -s e'`` and the identity
``s^2 + c^2 = 1``; initially they lie in outward-rounded enclosures of sin and cos over the
initial box, after a jump that changes e anywhere on the unit circle (tightly enclosed if e becomes
a constant). ``pi`` and transcendental functions of constants are fresh reals inside outward-rounded
enclosures. Every z3 answer other than unsat counts as a failed check, so a timeout can cost a
proof but never make one.
"""

from __future__ import annotations

import time as clock
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction

import z3

from ...ir import polynomial
from ...ir.nodes import COMPARISONS, Expr, Op, Property, PropertyKind, System, Type, apply, mode_test, transform, var, walk
from ...ir.printer import to_source
from ...ir.simplify import specialize
from ...ir.symbolic import NotDifferentiable, lie_derivative
from ..numeric.interval import DomainError, Interval, constant_enclosures, evaluate_interval, range_enclosure, value_enclosure
from ..verdict import Bound, Method, PropertyResult, Verdict
from .bmc import ModeSpace
from .z3enc import Encoder, Symbols, Unsupported, is_static, lift_choices, mode_flows, normal_form, rational, relaxed

METHOD = Method.INDUCTION
QUERY_SLICE = 2.0  # seconds z3 may spend on one query before it counts as failed
_TRIG = frozenset({Op.SIN, Op.COS})
_CHOICES = frozenset({Op.ABS, Op.MIN, Op.MAX, Op.ITE})
_TIME = "time"


# ---------------------------------------------------------------- the candidate


@dataclass(frozen=True)
class Conjunct:
    label: str  # where it comes from: "property" or "invariant NAME"
    expr: Expr  # boolean, lets inlined, sin/cos recast

    @property
    def text(self) -> str:
        return to_source(self.expr)


def split_conjuncts(expr: Expr) -> list[Expr]:
    """The top-level conjuncts of ``expr`` in negation normal form (choices lifted)."""
    nnf = normal_form(lift_choices(expr), lambda op, x, y: apply(op, x, y))
    out: list[Expr] = []
    stack = [nnf]
    while stack:
        e = stack.pop()
        if e.op is Op.AND:
            stack.extend(reversed(e.args))
        elif not (e.op is Op.BOOL and e.payload):
            out.append(e)
    return out


@dataclass(frozen=True)
class Atom:
    poly: Expr  # the atom is poly >= 0 (closed) or poly > 0 (strict)
    strict: bool


def atoms(expr: Expr) -> list[Atom]:
    """The comparisons of an NNF condition as ``p >= 0`` / ``p > 0`` atoms (an equation is two
    closed atoms, a disequation two strict ones)."""
    out: list[Atom] = []
    stack = [expr]
    while stack:
        node = stack.pop()
        if node.op in (Op.AND, Op.OR):
            stack.extend(node.args)
            continue
        if node.op not in COMPARISONS:
            continue
        x, y = node.args
        up, down = apply(Op.SUB, x, y), apply(Op.SUB, y, x)
        op = node.op
        if op in (Op.GE, Op.GT):
            out.append(Atom(up, op is Op.GT))
        elif op in (Op.LE, Op.LT):
            out.append(Atom(down, op is Op.LT))
        else:
            out += [Atom(up, op is Op.NE), Atom(down, op is Op.NE)]
    return out


# ---------------------------------------------------------------- sin / cos as states


class Recast:
    """Replaces sin(e) / cos(e) of changing polynomial arguments by new state names."""

    def __init__(self) -> None:
        self.args: dict[Expr, tuple[str, str]] = {}  # argument -> (sine name, cosine name)

    def __call__(self, expr: Expr) -> Expr:
        memo: dict[int, Expr] = {}

        def go(e: Expr) -> Expr:
            if id(e) in memo:
                return memo[id(e)]
            args = tuple(go(a) for a in e.args)
            out = e if all(a is b for a, b in zip(args, e.args)) else Expr(e.op, args, e.payload, e.type)
            if out.op in _TRIG and not is_static(out.args[0]):
                arg = out.args[0]
                if arg not in self.args:
                    text = to_source(arg)
                    self.args[arg] = (f"sin({text})", f"cos({text})")
                sine, cosine = self.args[arg]
                out = var(sine if out.op is Op.SIN else cosine)
            memo[id(e)] = out
            return out

        return go(expr)

    @property
    def names(self) -> list[str]:
        return [n for pair in self.args.values() for n in pair]

    def flows(self, flows: Mapping[str, Expr], state: list[str]) -> dict[str, Expr]:
        """The flows of the new states under ``flows`` (already recast)."""
        out = dict(flows)
        for arg, (sine, cosine) in list(self.args.items()):  # inner arguments were registered first
            rate = lie_derivative(arg, out, state)
            out[sine] = apply(Op.MUL, var(cosine), rate)
            out[cosine] = apply(Op.NEG, apply(Op.MUL, var(sine), rate))
        return {n: e for n, e in out.items() if n not in flows}


# ---------------------------------------------------------------- z3 encoding


class _Symbols(Symbols):
    """Symbols whose constants may involve pi or transcendental functions (enclosed)."""

    def __init__(self, system: System, params: Mapping[str, z3.ArithRef], enclose):
        super().__init__(system, params)
        self.enclose = enclose

    def constant(self, name: str) -> z3.ArithRef:
        if name not in self._constants:
            self._constants[name] = _Encoder(self).real(self.system.constants[name].value.expr)
        return self._constants[name]


class _Encoder(Encoder):
    """The exact encoder, plus pi and transcendental functions of constants as enclosed reals."""

    def _leaf(self, e: Expr) -> z3.ExprRef:
        if e.op is Op.PI:
            return self.symbols.enclose(e)
        return super()._leaf(e)

    def encode(self, expr: Expr) -> z3.ExprRef:
        memo: dict[int, z3.ExprRef] = {}

        def go(e: Expr) -> z3.ExprRef:
            key = id(e)
            if key not in memo:
                if e.op not in _CHOICES and e.type is Type.REAL and e.args and is_static(e) and _transcendental(e):
                    memo[key] = self.symbols.enclose(e)
                else:
                    memo[key] = self._leaf(e) if not e.args else self.apply(e, [go(a) for a in e.args])
            return memo[key]

        return go(expr)


def _transcendental(e: Expr) -> bool:
    return e.op in (Op.SIN, Op.COS, Op.TAN, Op.ASIN, Op.ACOS, Op.ATAN, Op.ATAN2, Op.EXP, Op.LOG)


# ---------------------------------------------------------------- the proof


@dataclass
class _Stats:
    queries: int = 0
    unknown: int = 0
    z3_seconds: float = 0.0


@dataclass
class _Failure:
    conjunct: Conjunct
    where: str


class _Out(Exception):
    """The deadline passed."""


@dataclass
class Prover:
    system: System
    deadline: float
    stats: _Stats = field(default_factory=_Stats)

    def __post_init__(self) -> None:
        system = self.system
        self.recast = Recast()
        self.space = ModeSpace(system)
        self.vectors = self.space.all_reachable()
        self.consts = constant_enclosures(system)
        self.param_box = {
            p.name: range_enclosure(p.range, self.consts) if p.range else value_enclosure(p.nominal, self.consts)
            for p in system.parameters.values()
        }
        self.params = {name: z3.Real(f"param!{name}") for name in system.parameters}
        self.symbols = _Symbols(system, self.params, self._enclose)
        self._enclosed: dict[Expr, z3.ArithRef] = {}
        # the vector fields of every reachable combination of modes, recast
        self.flows: dict[int, dict[str, Expr]] = {}
        for k in self.vectors:
            modes = self.space.modes(k)  # mode tests in a flow are folded: it stays polynomial
            self.flows[k] = {
                n: self.recast(specialize(e, modes, {}, fold_numbers=False)) for n, e in mode_flows(system, modes).items()
            }
        # recasting the guards, invariants and resets may add arguments; gather them all first
        for k in self.vectors:
            modes = self.space.modes(k)
            for automaton in system.automata:
                mode = automaton.mode(modes[automaton.name])
                for inv in mode.invariants:
                    self.recast(system.inline(inv.expr))
                for jump in mode.jumps:
                    self.recast(system.inline(jump.guard.expr))
                    for _, value in jump.resets:
                        self.recast(system.inline(value))

    # ------------------------------------------------ names and terms

    @property
    def state(self) -> list[str]:
        return list(self.system.variable_names) + self.recast.names

    def fresh_state(self, tag: str) -> dict[str, z3.ArithRef]:
        return {name: z3.Real(f"{tag}!{name}") for name in self.state + [_TIME]}

    def encoder(self, terms: Mapping[str, z3.ArithRef], k: int) -> _Encoder:
        variables = {n: t for n, t in terms.items() if n != _TIME}
        return _Encoder(self.symbols, variables=variables, time=terms[_TIME], modes=self.space.modes(k))

    def _enclose(self, e: Expr) -> z3.ArithRef:
        """A fresh real inside an outward-rounded enclosure of a constant expression."""
        if e not in self._enclosed:
            iv = evaluate_interval(e, params=self.param_box, consts=self.consts)
            if not isinstance(iv, Interval) or not iv.is_bounded:
                raise Unsupported(f"{to_source(e)} has no bounded enclosure")
            r = self.symbols.fresh("enclosed")
            self.symbols.side += [r >= rational(Fraction(iv.lo)), r <= rational(Fraction(iv.hi))]
            self._enclosed[e] = r
        return self._enclosed[e]

    def facts(self, terms: Mapping[str, z3.ArithRef]) -> list[z3.BoolRef]:
        """What holds of every state: time >= 0, the unit circle of each recast pair."""
        out = [terms[_TIME] >= 0]
        for sine, cosine in self.recast.args.values():
            out.append(terms[sine] * terms[sine] + terms[cosine] * terms[cosine] == 1)
        return out

    def parameter_ranges(self) -> list[z3.BoolRef]:
        out = []
        consts = _Encoder(self.symbols)
        for p in self.system.parameters.values():
            term = self.params[p.name]
            if p.range is None:
                out.append(term == consts.real(p.nominal.expr))
            else:
                out += [term >= consts.real(p.range.low.expr), term <= consts.real(p.range.high.expr)]
        return out

    def condition(self, expr: Expr, k: int) -> Expr:
        """A condition under mode vector k: mode tests folded, lets inlined, sin/cos recast."""
        return self.recast(specialize(self.system.inline(expr), self.space.modes(k), {}, fold_numbers=False))

    # ------------------------------------------------ z3

    def valid(self, assumptions: list[z3.BoolRef], goal: z3.BoolRef) -> bool:
        """True only when z3 shows that the assumptions imply the goal (unsat of the negation)."""
        left = self.deadline - clock.monotonic()
        if left <= 0:
            raise _Out
        solver = z3.Solver()
        solver.set("timeout", max(1, int(min(left, QUERY_SLICE) * 1000)))
        solver.add(self.parameter_ranges())
        solver.add(self.symbols.side)
        solver.add(assumptions)
        solver.add(z3.Not(goal))
        started = clock.monotonic()
        answer = solver.check()
        self.stats.queries += 1
        self.stats.z3_seconds += clock.monotonic() - started
        if answer == z3.unknown:
            self.stats.unknown += 1
        return answer == z3.unsat

    def obligations_hold(self) -> str | None:
        for condition, text in self.symbols.obligations:
            if not self.valid([], condition):
                return f"cannot show that {text} for every parameter value"
        return None

    # ------------------------------------------------ the three checks

    def initial_states(self) -> tuple[dict[str, z3.ArithRef], list[z3.BoolRef]]:
        terms = self.fresh_state("init")
        out = [terms[_TIME] == 0] + self.facts(terms)
        consts = _Encoder(self.symbols)
        box: dict[str, Interval] = {}
        for v in self.system.variables:
            term = terms[v.name]
            if v.initial_set is None:
                out.append(term == consts.real(v.nominal.expr))
                box[v.name] = value_enclosure(v.nominal, self.consts)
            else:
                out += [term >= consts.real(v.initial_set.low.expr), term <= consts.real(v.initial_set.high.expr)]
                box[v.name] = range_enclosure(v.initial_set, self.consts)
        for arg, (sine, cosine) in self.recast.args.items():
            around = evaluate_interval(arg, variables=box, params=self.param_box, consts=self.consts, time=Interval(0))
            out += _within(terms[sine], _trig(around, Op.SIN)) + _within(terms[cosine], _trig(around, Op.COS))
        return terms, out

    def check_init(self, conjuncts: list[Conjunct]) -> list[_Failure]:
        terms, init = self.initial_states()
        enc = self.encoder(terms, 0)
        return [
            _Failure(c, "the initial states") for c in conjuncts if not self.valid(init, enc.boolean(self.condition(c.expr, 0)))
        ]

    def check_jumps(self, conjuncts: list[Conjunct]) -> list[_Failure]:
        failed: dict[int, _Failure] = {}
        for k in self.vectors:
            for _, jump, target in self.space.successors(k):
                todo = [c for c in conjuncts if id(c) not in failed]
                if not todo:
                    return list(failed.values())
                pre = self.fresh_state("pre")
                enc = self.encoder(pre, k)
                guard = relaxed(self.condition(jump.guard.expr, k))
                assume = self.facts(pre) + [enc.boolean(guard)] + [enc.boolean(self.condition(c.expr, k)) for c in conjuncts]
                post, extra = self.after_reset(jump, pre, enc)
                post_enc = self.encoder(post, target)
                for c in todo:
                    goal = post_enc.boolean(self.condition(c.expr, target))
                    if not self.valid(assume + extra, goal):
                        failed[id(c)] = _Failure(c, f"the jump {jump.automaton}.{jump.source} -> {jump.target}")
        return list(failed.values())

    def after_reset(self, jump, pre: dict[str, z3.ArithRef], enc: _Encoder) -> tuple[dict[str, z3.ArithRef], list[z3.BoolRef]]:
        """The post-jump terms, and what is known of the recast states after the jump."""
        post = dict(pre)
        resets = {name: self.system.inline(value) for name, value in jump.resets}
        for name, value in resets.items():
            post[name] = enc.real(self.recast(value))
        extra: list[z3.BoolRef] = []
        for arg, (sine, cosine) in self.recast.args.items():
            if not ({n.payload for n in walk(arg) if n.op is Op.VAR} & resets.keys()):
                continue
            new_arg = transform(arg, lambda n: resets.get(n.payload) if n.op is Op.VAR else None)
            s, c = self.symbols.fresh("sin"), self.symbols.fresh("cos")
            extra.append(s * s + c * c == 1)
            if is_static(new_arg):
                around = evaluate_interval(new_arg, params=self.param_box, consts=self.consts)
                extra += _within(s, _trig(around, Op.SIN)) + _within(c, _trig(around, Op.COS))
            post[sine], post[cosine] = s, c
        return post, extra

    def check_flows(self, conjuncts: list[Conjunct]) -> list[_Failure]:
        failed: dict[int, _Failure] = {}
        for k in self.vectors:
            pending = self.unestablished(conjuncts, k)
            for c in pending:
                if id(c) not in failed:
                    failed[id(c)] = _Failure(c, f"the flow in {_modes_text(self.space.modes(k))}")
        return list(failed.values())

    def unestablished(self, conjuncts: list[Conjunct], k: int) -> list[Conjunct]:
        """The conjuncts that the differential cut chain cannot establish in mode vector k."""
        system = self.system
        modes = self.space.modes(k)
        flows = dict(self.flows[k])
        state = self.state
        try:
            flows.update(self.recast.flows(flows, state))
        except NotDifferentiable as exc:
            raise Unsupported(f"a recast sin/cos argument is not differentiable: {exc}") from None
        analytic = not any(n.op in _CHOICES and not is_static(n) for e in flows.values() for n in walk(e))
        terms = self.fresh_state(f"flow{k}")
        enc = self.encoder(terms, k)
        domain = self.facts(terms)
        guards = []
        for automaton in system.automata:
            mode = automaton.mode(modes[automaton.name])
            for inv in mode.invariants:
                domain.append(enc.boolean(relaxed(self.condition(inv.expr, k))))
            guards += [self.condition(j.guard.expr, k) for j in mode.jumps]
        if guards:
            anyone = guards[0]
            for g in guards[1:]:
                anyone = apply(Op.OR, anyone, g)
            domain.append(enc.boolean(relaxed(apply(Op.NOT, anyone))))
        pending = list(conjuncts)
        progress = True
        while pending and progress:
            progress = False
            for c in list(pending):
                if self.established(c, k, flows, state, enc, domain, analytic):
                    domain.append(enc.boolean(self.condition(c.expr, k)))
                    pending.remove(c)
                    progress = True
        return pending

    def established(self, c: Conjunct, k: int, flows, state, enc: _Encoder, domain: list, analytic: bool) -> bool:
        expr = self.condition(c.expr, k)
        parts = atoms(expr)
        if any(a.strict for a in parts) and not analytic:
            return False
        inside = enc.boolean(expr)
        closure = enc.boolean(relaxed(expr))
        for a in parts:
            try:
                derivative = lie_derivative(a.poly, flows, state)
            except NotDifferentiable:
                return False
            if self.darboux(a.poly, derivative):
                continue
            p = enc.real(a.poly)
            if self.valid(domain, p > 0 if a.strict else p >= 0):
                continue
            rate = enc.real(derivative)
            if self.valid(domain, rate >= 0):
                continue
            if not self.valid(domain + [closure if a.strict else inside, p == 0], rate > 0):
                return False
        return True

    def darboux(self, p: Expr, rate: Expr) -> bool:
        """p' = q p exactly (q a polynomial): then p(t) = p(0) exp(integral of q), so the sign of
        p, and p = 0, never change along a flow."""
        exact = polynomial.exact_constants(self.system)
        try:
            pp = polynomial.from_expr(p, exact)
            _, rest = polynomial.divide(polynomial.from_expr(rate, exact), pp) if pp else ({}, {1: 1})
        except polynomial.NotAPolynomial:
            return False
        return not rest

    def implies_everywhere(self, conjuncts: list[Conjunct], goal: Expr) -> str | None:
        """None when the conjuncts imply ``goal`` in every mode vector, else where they do not."""
        for k in self.vectors:
            terms = self.fresh_state(f"goal{k}")
            enc = self.encoder(terms, k)
            assume = self.facts(terms) + [enc.boolean(self.condition(c.expr, k)) for c in conjuncts]
            if not self.valid(assume, enc.boolean(self.condition(goal, k))):
                return _modes_text(self.space.modes(k))
        return None


def _within(term: z3.ArithRef, iv: Interval) -> list[z3.BoolRef]:
    return [term >= rational(Fraction(iv.lo)), term <= rational(Fraction(iv.hi))]


def _trig(iv: Interval, op: Op) -> Interval:
    out = iv.sin() if op is Op.SIN else iv.cos()
    return Interval(max(out.lo, -1.0), min(out.hi, 1.0))


def _origins(conjuncts: list[Conjunct]) -> str:
    """Where the conjuncts come from, e.g. "the property, invariants a, b, 2 mode invariants"."""
    labels = [c.label for c in conjuncts]
    stated = list(
        dict.fromkeys(
            label[len("invariant ") :]
            for label in labels
            if label.startswith("invariant ") and not label.startswith("invariant of ")
        )
    )
    modes = len({label for label in labels if label.startswith("invariant of ")})
    parts = ["the property"] if "property" in labels else []
    if stated:
        parts.append(f"invariant{'s' if len(stated) != 1 else ''} {', '.join(stated)}")
    if modes:
        parts.append(f"{modes} mode invariant{'s' if modes != 1 else ''}")
    return ", ".join(parts) or "none"


def _modes_text(modes: Mapping[str, str]) -> str:
    return ", ".join(f"{a}.{m}" for a, m in modes.items())


# ---------------------------------------------------------------- entry point


def check_induction(system: System, prop: Property, *, timeout_s: float = 30.0) -> PropertyResult:
    """Decide ``always P`` / ``reachable P`` for all time by an inductive invariant (module doc)."""
    started = clock.monotonic()

    def result(verdict: Verdict, reason: str, stats: _Stats | None = None) -> PropertyResult:
        details = (
            {}
            if stats is None
            else {"queries": stats.queries, "z3_unknown": stats.unknown, "z3_seconds": round(stats.z3_seconds, 4)}
        )
        return PropertyResult(
            prop.name, prop.kind, verdict, Bound(None), METHOD, clock.monotonic() - started, reason, None, details
        )

    if prop.kind is PropertyKind.EVENTUALLY:
        return result(Verdict.UNKNOWN, "induction proves only always and unreachable")
    condition = system.inline(prop.condition.expr)
    safe = condition if prop.kind is PropertyKind.ALWAYS else apply(Op.NOT, condition)
    try:
        prover = Prover(system, started + timeout_s)
        candidates = [Conjunct("property", prover.recast(e)) for e in split_conjuncts(safe)]
        for name, cond in system.invariants:
            candidates += [Conjunct(f"invariant {name}", prover.recast(e)) for e in split_conjuncts(system.inline(cond.expr))]
        for automaton in system.automata:  # a mode's invariant holds wherever a flow in it is
            for mode in automaton.modes:
                for inv in mode.invariants:
                    claim = apply(Op.IMPLIES, mode_test(automaton.name, mode.name), system.inline(inv.expr))
                    candidates += [
                        Conjunct(f"invariant of {automaton.name}.{mode.name}", prover.recast(e)) for e in split_conjuncts(claim)
                    ]
        goal = prover.recast(safe)
        dropped: list[_Failure] = []
        current = list(candidates)
        while True:
            failures = prover.check_init(current)
            if not failures:
                failures = prover.check_jumps(current)
            if not failures:
                failures = prover.check_flows(current)
            if not failures:
                break
            dropped += failures
            gone = {id(f.conjunct) for f in failures}
            current = [c for c in current if id(c) not in gone]
        obligation = prover.obligations_hold()
        if obligation is not None:
            return result(Verdict.UNKNOWN, f"induction: {obligation}", prover.stats)
        where = prover.implies_everywhere(current, goal)
    except _Out:
        return result(Verdict.UNKNOWN, "induction: out of time")
    except (Unsupported, NotDifferentiable, DomainError) as exc:
        return result(Verdict.UNKNOWN, f"induction: {exc}")
    stats = prover.stats
    if where is None:
        verdict = Verdict.PROVED if prop.kind is PropertyKind.ALWAYS else Verdict.UNREACHABLE
        n, k = len(current), len(prover.vectors)
        out = result(
            verdict,
            f"inductive invariant of {n} conjunct{'s' if n != 1 else ''} ({_origins(current)}), preserved "
            f"by every jump and flow of {k} mode combination{'s' if k != 1 else ''} "
            f"({stats.queries} z3 queries)",
            stats,
        )
        out.details["invariant"] = [f"{c.text}  [{c.label}]" for c in current]
        return out
    unknowns = f"; {stats.unknown} z3 queries unanswered" if stats.unknown else ""
    if dropped:
        lost = "; ".join(f"{f.conjunct.text} ({f.conjunct.label}) by {f.where}" for f in dropped[:3])
        more = f" and {len(dropped) - 3} more" if len(dropped) > 3 else ""
        why = f"not preserved: {lost}{more}"
    else:
        why = f"the invariant does not imply the property in {where}"
    return result(
        Verdict.UNKNOWN,
        f"induction: {why}{unknowns} (an inductive strengthening stated as 'invariant NAME: COND' may decide it)",
        stats,
    )
