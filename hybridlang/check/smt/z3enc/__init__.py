"""IR -> z3, exactly: expressions, polynomial closed forms of flows, and conditions over a segment.

Three pure encoders, all walkers over the one IR (``hybridlang.ir``):

``Encoder``
    An expression over given z3 terms for the variables, parameters, time and modes. Numbers stay
    exact rationals (``z3.RatVal``); a constant is encoded from its defining expression. Supported:
    ``+ - *``; ``/`` by a divisor that is fixed during a run (numbers, constants, parameters: the
    obligation ``divisor != 0`` is recorded); ``^`` with a non-negative integer exponent; ``abs``,
    ``min``, ``max``, ``if``, comparisons, logic, mode tests, ``time``; ``sqrt`` of an argument fixed
    during a run, as a fresh r with ``arg >= 0 -> (r >= 0 and r*r == arg)`` (the obligation
    ``arg >= 0`` is recorded). ``pi`` and the transcendental functions raise ``Unsupported``, as do
    division by, and ``sqrt`` of, a quantity that changes during a run.

``closed_form``
    The solution of one combination of modes' flows from a symbolic start state, as polynomials in
    the time tau since the segment began. It exists when every derivative is polynomial in the
    variables, parameters and time and no variable's flow depends (through others) on itself: the
    flow is nilpotent, x(tau) = sum_k tau^k/k! L^k x is finite, and integrating the variables in
    dependency order gives it. Otherwise ``NotPolynomial``.

``exists_in``
    "Some tau in [0, d) (or [0, d]) satisfies C", quantifier free, for a condition C whose atoms
    are polynomials in tau of degree <= 2: the truth of C can change only at a root of an atom, so
    it suffices to test C at 0, at each root in (0, d), and just right of each of them (the right
    limit of an atom's sign is the sign of its first non-zero derivative). Roots are exact: -a/b
    for a linear atom with a numeric slope, otherwise fresh variables pinned by defining equations
    (a quadratic with a numeric leading coefficient: (-b -+ s) / 2c with s >= 0, s^2 = b^2 - 4ac;
    a symbolic one: both roots, ordered, with Vieta's sum). An atom of higher degree falls back to
    a z3 ``Exists`` (decided by z3's quantifier engine, which may answer unknown).

Also the IR rewrites these need: ``lift_choices`` (if / abs / min / max out of comparisons),
``relaxed`` (a closed superset of a guard: where it holds at an instant or just after it, the
relaxation holds at that instant) and ``with_margin`` (a violation by at least a margin).

Modules: ``expressions`` (``Encoder``, ``Symbols``), ``polynomials`` (``Poly``, ``roots``),
``closed`` (``PolyEncoder``, ``closed_form``), ``segment`` (``condition``, ``exists_in``),
``rewrites`` (``lift_choices``, ``normal_form``, ``relaxed``, ``with_margin``).
"""

from .closed import PolyEncoder, closed_form, mode_flows
from .expressions import (
    MAX_POWER,
    Encoder,
    ModeValue,
    NotPolynomial,
    Symbols,
    Unsupported,
    compare,
    exact_value,
    is_static,
    power,
)
from .polynomials import Poly, Root, poly_key, rational, roots
from .rewrites import lift_choices, normal_form, relaxed, with_margin
from .segment import Atom, Cond, Node, atoms_of, condition, exists_in, holds_at, holds_right_of, right_sign

__all__ = [
    "MAX_POWER",
    "Atom",
    "Cond",
    "Encoder",
    "ModeValue",
    "Node",
    "NotPolynomial",
    "Poly",
    "PolyEncoder",
    "Root",
    "Symbols",
    "Unsupported",
    "atoms_of",
    "closed_form",
    "compare",
    "condition",
    "exact_value",
    "exists_in",
    "holds_at",
    "holds_right_of",
    "is_static",
    "lift_choices",
    "mode_flows",
    "normal_form",
    "poly_key",
    "power",
    "rational",
    "relaxed",
    "right_sign",
    "roots",
    "with_margin",
]
