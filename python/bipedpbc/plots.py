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


def gait_figures(model: Model, gait, outdir: Path, prefix: str = "gait") -> dict:
    """Figures of a gait on its periodic orbit: virtual constraints h_d(theta), joint torques,
    ground reaction and friction use, swing-foot path, and stick-figure snapshots of one step.
    Returns {name: path}."""
    from ._core import ZeroDynamics

    plt = _pyplot()
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    zd = ZeroDynamics(model, gait, 64)
    d = zd.sample(401)
    t, th = d["t"], d["theta"]
    names = ["q1 (stance hip)", "q2 (swing hip)", "q3 (stance knee)", "q4 (swing knee)"]
    paths = {}

    fig, ax = plt.subplots(figsize=(6, 3.8))
    for i in range(4):
        ax.plot(th, d["q"][:, i], label=names[i])
    ax.plot(th, d["q"][:, 4], "k--", label="q5 (torso)")
    ax.set_xlabel("θ [rad]")
    ax.set_ylabel("angle [rad]")
    ax.set_title("Virtual constraints h_d(θ) over one step")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    paths["constraints"] = outdir / f"{prefix}_constraints.png"
    fig.savefig(paths["constraints"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 3.8))
    for i in range(4):
        ax.plot(t, d["u"][:, i], label=["u1 stance hip", "u2 swing hip", "u3 stance knee", "u4 swing knee"][i])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("torque [N m]")
    ax.set_title("Joint torques on the periodic orbit")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    paths["torques"] = outdir / f"{prefix}_torques.png"
    fig.savefig(paths["torques"], dpi=110)
    plt.close(fig)

    F = d["stance_force"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
    a1.plot(t, F[:, 1], label="normal F_n")
    a1.plot(t, F[:, 0], label="tangential F_t")
    a1.set_ylabel("force [N]")
    a1.set_title("Ground reaction on the stance foot")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    a2.plot(t, np.abs(F[:, 0]) / F[:, 1], label="|F_t| / F_n")
    a2.axhline(0.6, color="r", ls="--", label="μ = 0.6")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("friction use")
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    fig.tight_layout()
    paths["ground_reaction"] = outdir / f"{prefix}_ground_reaction.png"
    fig.savefig(paths["ground_reaction"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    for k, i in enumerate(np.linspace(0, len(th) - 1, 7).astype(int)):
        draw_robot(model, d["q"][i], ax, alpha=0.35 + 0.1 * k)
    ax.plot(d["swing_foot"][:, 0], d["swing_foot"][:, 1], "r:", lw=1, label="swing foot path")
    ax.axhline(0, color="k", lw=1)
    ax.set_title(f"One step: T = {zd.analysis.period:.3f} s, S = {zd.analysis.step_length:.3f} m")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    paths["snapshots"] = outdir / f"{prefix}_snapshots.png"
    fig.savefig(paths["snapshots"], dpi=110)
    plt.close(fig)
    return paths
