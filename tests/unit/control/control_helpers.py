"""Helpers of the control tests, in a module of their own name: "from conftest import" finds
whichever conftest the whole suite imported last, not this folder's."""

from __future__ import annotations

import numpy as np


def settings_for(mode: str, **kw):
    """The paper's settings for a base-reference mode (Q_b = 20 quadratic, 2 hybrid)."""
    from armstone.control.settings import MPCSettings

    w = {"quadratic": 20.0, "barrier": 0.0, "hybrid": 2.0}[mode]
    return MPCSettings(mode=mode, base_weights=(w, w, w), **kw)


def start_state(robot, reference) -> np.ndarray:
    """The base on its reference's first pose, the arm at home (the MPC settles it onto the path)."""
    return np.concatenate([reference.base_xyyaw[0], robot.q_home])
