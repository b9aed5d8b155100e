"""Figures: stick drawings of the robot (more to come with the gait and the simulations)."""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ._core import Model

# Drawing order of the chain: stance leg up to the hip, the torso, the swing leg down.
_STANCE = ("stance_foot", "stance_knee", "hip")
_SWING = ("hip", "swing_knee", "swing_foot")
_TORSO = ("hip", "torso_top")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")  # files only, no display needed
    import matplotlib.pyplot as plt

    return plt


def draw_robot(model: Model, q: Sequence[float], ax=None, *, color_stance="tab:blue",
               color_swing="tab:red", color_torso="0.3", alpha: float = 1.0, offset_x: float = 0.0,
               label_points: bool = False):
    """Draws the robot at configuration q (stance foot at (offset_x, 0)) on a matplotlib axis."""
    plt = _pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(4, 5))
    pts = {k: np.asarray(v) + np.array([offset_x, 0.0]) for k, v in model.points(q).items()}
    for chain, color in ((_STANCE, color_stance), (_SWING, color_swing), (_TORSO, color_torso)):
        xy = np.array([pts[k] for k in chain])
        ax.plot(xy[:, 0], xy[:, 1], "-o", color=color, lw=3, ms=4, alpha=alpha)
    if label_points:
        for name, p in pts.items():
            ax.annotate(name.replace("_", " "), p, textcoords="offset points", xytext=(6, -3), fontsize=7)
    ax.set_aspect("equal")
    return ax


def save_robot_png(model: Model, q: Sequence[float], path: Path, title: Optional[str] = None) -> Path:
    """Stick figure of the robot at q with the ground line, written to a PNG."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(4.5, 5.5))
    draw_robot(model, q, ax, label_points=True)
    ax.axhline(0.0, color="k", lw=1)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(title or f"theta = {model.theta(q):+.3f} rad")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
