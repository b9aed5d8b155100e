"""Draws docs/figures/conventions.png: the coordinates q1..q5 and theta on the robot.

Run: .venv/bin/python docs/scripts/conventions_figure.py
"""
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import bipedpbc as bp  # noqa: E402
from bipedpbc.plots import draw_robot  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "figures" / "conventions.png"


def arc(ax, center, start, stop, radius, label, color):
    """Arc from angle `start` to `stop`, both measured from the upward vertical toward +x."""
    a = np.linspace(start, stop, 40)
    ax.plot(center[0] + radius * np.sin(a), center[1] + radius * np.cos(a), color=color, lw=1.2)
    tip = np.array([np.sin(stop), np.cos(stop)]) * radius + center
    ax.annotate("", xy=tip, xytext=center + radius * np.array([np.sin(a[-3]), np.cos(a[-3])]),
                arrowprops=dict(arrowstyle="->", color=color, lw=1.2))
    mid = 0.5 * (start + stop)
    ax.text(*(center + 1.35 * radius * np.array([np.sin(mid), np.cos(mid)])), label, color=color,
            ha="center", va="center", fontsize=10)


def main():
    model = bp.Model.rabbit()
    q = np.array([0.2, 0.9, 0.6, 1.0, 0.25])
    phi = model.absolute_angles(q)  # stance tibia, stance femur, torso, swing femur, swing tibia
    P = model.points(q)
    fig, ax = plt.subplots(figsize=(6, 7.5))
    draw_robot(model, q, ax, label_points=False)
    ax.axhline(0, color="k", lw=1)
    ax.plot([P["hip"][0]] * 2, [P["hip"][1], P["hip"][1] + 0.35], "k:", lw=0.8)
    ax.plot([0, 0], [0, 0.55], "k:", lw=0.8)
    ax.plot([0, P["hip"][0]], [0, P["hip"][1]], "--", color="tab:green", lw=1)
    hip = P["hip"]
    down = -np.array([np.sin(phi[2]), np.cos(phi[2])])  # torso line continued below the hip
    ax.plot([hip[0], hip[0] + 0.35 * down[0]], [hip[1], hip[1] + 0.35 * down[1]], ":", color="0.3", lw=1)
    for knee, femur in (("stance_knee", phi[1]), ("swing_knee", phi[3])):
        d = -np.array([np.sin(femur), np.cos(femur)])  # femur line continued below the knee
        c = P[knee]
        ax.plot([c[0], c[0] + 0.2 * d[0]], [c[1], c[1] + 0.2 * d[1]], ":", color="0.3", lw=1)
    arc(ax, hip, 0.0, phi[2], 0.30, "q5", "0.2")
    # Hip angles: from the torso line continued downward (angle phi_torso + pi) to the femur.
    arc(ax, hip, phi[2] + np.pi, phi[1] + np.pi, 0.24, "q1", "tab:blue")
    arc(ax, hip, phi[2] + np.pi, phi[3] + np.pi, 0.14, "q2", "tab:red")
    # Knee angles: from the femur line continued to the tibia.
    arc(ax, P["stance_knee"], phi[1] + np.pi, phi[0] + np.pi, 0.12, "q3", "tab:blue")
    arc(ax, P["swing_knee"], phi[3] + np.pi, phi[4] + np.pi, 0.12, "q4", "tab:red")
    arc(ax, np.zeros(2), 0.0, model.theta(q), 0.30, "θ", "tab:green")
    ax.annotate("x", xy=(0.55, -0.08), fontsize=10)
    ax.annotate("", xy=(0.55, -0.05), xytext=(0.35, -0.05), arrowprops=dict(arrowstyle="->"))
    ax.set_title("Coordinates (all drawn positive): q1 q3 stance leg (blue),\n"
                 "q2 q4 swing leg (red), q5 torso, θ stance foot → hip", fontsize=10)
    ax.set_xlim(-0.7, 0.7)
    ax.set_ylim(-0.15, 1.5)
    ax.set_xlabel("x [m] (walking direction)")
    ax.set_ylabel("z [m]")
    fig.tight_layout()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=110)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
