"""The three actions of the balloon (the paper's Table 1), one definition for the simulator's
kernels (which take their integer values), the policies and the Gymnasium action space."""

from __future__ import annotations

from enum import IntEnum


class Action(IntEnum):
    """A venting action: its vertical-speed distribution is `sim.descend_ms`, `stay_ms`, `ascend_ms`."""

    DESCEND = 0
    STAY = 1
    ASCEND = 2


N_ACTIONS = len(Action)
