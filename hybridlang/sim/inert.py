"""Crossings that cannot matter: a static screen that lets the single run skip locating a
step's crossings when, wherever they lie, no guard can hold and no invariant can fail there.

The screen is three-valued (``ir.kleene``): at the crossing of each changed atom, the guards
and invariants are evaluated knowing only what the crossing rule's evaluation there is sure to
see (that atom's own value at its crossing, and the atoms of the same two sides, whose
lhs - rhs is that atom's), every other atom unknown. A verdict of "inert" is then exact: the
rule would have found nothing. It is decided once per (mode vector, booleans before, after).
"""

from __future__ import annotations

from ..ir.kleene import TRUTH_BY_SIGN, kleene
from ..ir.nodes import Op
from .instants import AT_ZERO, off_boundary_truth

# the sign of an atom's g = lhs - rhs at a located crossing (an instant where its tracked sign is
# the new one), from the atom's operator and its tracked sign before: g < 0, g <= 0, g > 0, g >= 0
_NEW_SIGN = {
    (Op.LT, True): "ge",
    (Op.LT, False): "lt",
    (Op.LE, True): "gt",
    (Op.LE, False): "le",
    (Op.GE, True): "lt",
    (Op.GE, False): "ge",
    (Op.GT, True): "le",
    (Op.GT, False): "gt",
    (Op.EQ, True): "le",
    (Op.EQ, False): "gt",
    (Op.NE, True): "le",
    (Op.NE, False): "gt",
}


def by_node(values: dict):
    """ir.kleene's atom callback: an atom's truth given by node (its id) in ``values``, the
    nodes the compiled conditions read as atoms; every other comparison unknown."""
    return lambda atom: values.get(id(atom))


def crossings_inert(conditions, groups: tuple[int, ...], mask: int, new_mask: int) -> bool:
    """Whether the atoms that changed from ``mask`` to ``new_mask`` can take no jump and break no
    invariant wherever their crossings lie (see the module docstring). ``conditions``: the mode
    vector's run_state.Conditions; ``groups``: per atom, the first atom of the same two sides.

    Holds for the located instants only if each changed atom already shows its new sign on
    the dense output at the step's end (``firstlook.ends_show_new_signs``), where the location
    starts, and no atom turns towards 0 inside the step (checked by the caller)."""
    exprs = conditions.atoms
    changed = mask ^ new_mask
    for k, atom in enumerate(exprs):
        if not changed >> k & 1:
            continue
        group = [(j, other) for j, other in enumerate(exprs) if groups[j] == groups[k]]
        sign = _NEW_SIGN[(atom.op, bool(mask >> k & 1))]  # of g_k at its located crossing
        after = _just_after(group, k, sign, mask, changed)
        # and at the crossing instant itself, where the crossing atoms are 0 (the crossing rule);
        # where each changed atom of the group stands at 0 as it stood before its crossing (it
        # leaves the set where it holds), that is the state the guards were false in before
        if all(AT_ZERO[other.op] == off_boundary_truth(other.op, bool(mask >> j & 1)) for j, other in group if changed >> j & 1):
            if not _quiet(conditions, after):
                return False
            continue
        if not (_quiet(conditions, after) and _quiet(conditions, _at_instant(group, k, sign, changed))):
            return False
    return True


def _just_after(group: list, k: int, sign: str, mask: int, changed: int) -> dict:
    """The truths of the atoms of k's group (by node) just after k's crossing, as far as known."""
    values: dict[int, bool | None] = {}  # by node: the atoms compiled into the conditions are these nodes
    for j, other in group:
        seen = TRUTH_BY_SIGN[other.op][sign]  # evaluated on the state there: g_j is g_k
        if changed >> j & 1 and other.op is not Op.NE:  # a crossing value when its crossing coincides
            forced = True if other.op is Op.EQ else not (mask >> j & 1)
            values[id(other)] = forced if j == k or seen == forced else None
        else:
            values[id(other)] = seen
    return values


def _at_instant(group: list, k: int, sign: str, changed: int) -> dict:
    """The truths of the atoms of k's group (by node) at k's crossing instant, as far as known."""
    values: dict[int, bool | None] = {}
    for j, other in group:
        seen = TRUTH_BY_SIGN[other.op][sign]
        if changed >> j & 1:
            values[id(other)] = AT_ZERO[other.op] if j == k or seen == AT_ZERO[other.op] else None
        else:
            values[id(other)] = seen
    return values


def _quiet(conditions, values: dict) -> bool:
    """Every guard surely false and every invariant surely true, given ``values``."""
    truth = by_node(values)
    return all(kleene(g, truth) is False for g in conditions.guards) and all(
        kleene(c, truth) is True for c in conditions.invariants
    )
