"""A Lohner deviation kept as a queue of the steps' remainders, each mapped by point matrices.

``lohner.Deviation`` re-wraps the whole deviation into one parallelepiped at every step: its box
B' = [T'^-1] [Phi] T B takes the interval Jacobian's radius times the whole deviation each step,
and the QR frame's off-diagonal terms, so that on Laub-Loomis (7 values, half-width 0.05) the
deviation grows as exp(1.2 t) while the true linearised flow first stretches by 3 and then
contracts (verification/arch/FINDINGS.md, 2026-12-25 "Symbolic remainders"). Here, as in Flow*'s
symbolic remainders, the deviation is the sum

    delta = base + sum_j M_j b_j,     b_j in B_j,

of a QR parallelepiped ``base`` (the oldest terms, folded in) and a queue of the last steps'
remainders B_j, each with the product M_j of the point matrices of the steps since it arose.
One step with Phi in [phi] maps delta to Phi delta + r (r in ``local``); writing Phi = P + E
with P = mid [phi] and |E| <= rad [phi],

    Phi delta + r = P base + sum_j (P M_j) b_j + (E delta + r),

and E delta lies in the box rad[phi] |hull(delta)|: a new term of the queue, together with
``local``. So only the radius of the interval Jacobian, times the (small) deviation, and the
local errors enter as boxes; the flow's stretching and turning act on each term exactly
(up to the rounding of the products, which ``IMat`` bounds). A queue longer than ``QUEUE``
folds its oldest term into ``base``: B_base + [T^-1] M_j B_j, wrapped once.

Soundness: every set above contains the one it replaces (each product and sum an ``IMat``
operation enclosing the real one; ``Deviation.advance`` with the point matrix P; the fold
maps M_j B_j into the base's frame by a verified inverse).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .lohner import Deviation, IMat, identity, verified_inverse

QUEUE = 48  # terms kept apart before the oldest is folded into the base
LOOSE = 1e-6  # ... or once its product's radius is more than this of its size


@dataclass
class Queued:
    """The deviation base + sum_j M_j B_j (``base`` None: no base; ``terms`` None: this form
    is given up), and beside it the same set carried as one QR parallelepiped (``qr``:
    ``lohner.Deviation`` on the same steps, None once its frame could not be inverted); the hull
    is the meet of the two hulls. Each contains every deviation on its own, so the meet is never
    wider than the plain Lohner method's. At least one of the two forms is kept."""

    n: int
    base: Deviation | None = None
    terms: list[tuple[IMat, IMat]] | None = field(default_factory=list)  # (M_j, B_j)
    qr: Deviation | None = None

    @staticmethod
    def from_box(lo, hi) -> Queued:
        box = IMat.from_bounds(lo, hi)
        n = len(box.mid)
        return Queued(n, None, [(identity(n), box)], Deviation(np.eye(n), box))

    def hull(self) -> IMat:
        """An interval vector containing the set."""
        if self.terms is None:
            assert self.qr is not None  # (one form is kept)
            return self.qr.hull()
        total = IMat.point(np.zeros(self.n)) if self.base is None else self.base.hull()
        for M, B in self.terms:
            total = total + M @ B
        if self.qr is None:
            return total
        other = self.qr.hull()
        return IMat.from_bounds(np.maximum(total.lo, other.lo), np.minimum(total.hi, other.hi))

    def advance(self, phi: IMat, local: IMat, *, or_keep: bool = False) -> Queued | None:
        """The image {Phi delta + r : Phi in [phi], delta in self, r in local} (see the module
        doc); None when no frame of it can be inverted reliably. ``or_keep``: passed to the
        parallelepipeds' ``Deviation.advance``."""
        qr = None if self.qr is None else self.qr.advance(phi, local, or_keep=or_keep)
        lost = None if qr is None else Queued(self.n, None, None, qr)  # (the queue given up)
        if self.terms is None:
            return lost
        P = IMat.point(phi.mid)
        spread = IMat(np.zeros_like(phi.rad), phi.rad) @ self.hull()  # E delta, |E| <= rad [phi]
        fresh = local + spread
        base: Deviation | None = None
        if self.base is not None:
            base = self.base.advance(P, IMat.point(np.zeros(self.n)), or_keep=or_keep)
            if base is None:
                return lost
        terms = [(P @ M, B) for M, B in self.terms]
        terms.append((identity(self.n), fresh))
        # the oldest terms, and any whose product has gathered a wide radius (the rounding of
        # P M grows as |P| rad M: on a strongly non-normal flow faster than the flow itself),
        # folded into the base
        while terms and (len(terms) > QUEUE or _loose(terms[0][0])):
            (M, B), terms = terms[0], terms[1:]
            base = _fold(base, M @ B)
            if base is None:
                return lost
        if not all(np.all(np.isfinite(M.rad)) and np.all(np.isfinite(B.rad)) for M, B in terms):
            return lost
        return Queued(self.n, base, terms, qr)


def _loose(M: IMat) -> bool:
    """Whether the product's radius is more than LOOSE of its size (row sums)."""
    return bool(np.max(M.rad.sum(axis=-1)) > LOOSE * np.max(np.abs(M.mid).sum(axis=-1)))


def _fold(base: Deviation | None, box: IMat) -> Deviation | None:
    """base + box (an interval vector) as one parallelepiped in the base's frame."""
    if base is None:
        return Deviation(np.eye(len(box.mid)), box)
    inverse = verified_inverse(base.T)
    if inverse is None:
        return None
    B = base.B + inverse @ box
    if not (np.all(np.isfinite(B.mid)) and np.all(np.isfinite(B.rad))):
        return None
    return Deviation(base.T, B)


__all__ = ["QUEUE", "Queued"]
