"""The loop every hand-written baseline shares: integrate until a terminal event, reset, repeat."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

RTOL, ATOL, METHOD = 1e-9, 1e-12, "DOP853"  # hybridlang's SimOptions defaults


def until_event(rhs, t: float, y: np.ndarray, until: float, event=None, direction: float = 1.0):
    """Integrate from (t, y) to the first event (a crossing of ``event`` in ``direction``) or ``until``.

    Returns (t, y, hit): the event instant and state, or the end time and state.
    """
    events = None
    if event is not None:
        event.terminal = True
        event.direction = direction
        events = [event]
    sol = solve_ivp(rhs, (t, until), y, method=METHOD, rtol=RTOL, atol=ATOL, events=events)
    if sol.status < 0:
        raise RuntimeError(sol.message)
    if events is not None and len(sol.t_events[0]):
        return float(sol.t_events[0][0]), np.array(sol.y_events[0][0]), True
    return float(sol.t[-1]), sol.y[:, -1].copy(), False
