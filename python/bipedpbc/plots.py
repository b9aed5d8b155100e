"""Figures: stick drawings of the robot (more to come with the gait and the simulations)."""
from __future__ import annotations

from pathlib import Path
from typing import Dict, Optional, Sequence

import numpy as np

from ._core import Model
from .files import write_with

# Drawing order of the chain: stance leg up to the hip, the torso, the swing leg down.
_STANCE = ("stance_foot", "stance_knee", "hip")
_SWING = ("hip", "swing_knee", "swing_foot")
_TORSO = ("hip", "torso_top")


def _chains(model) -> tuple:
    """(stance, swing, torso) point names of `model`: RABBIT's Model, or any RobotModel, whose
    point names run stance foot .. hip, torso top, swing joints .. swing foot."""
    if not hasattr(model, "description"):
        return _STANCE, _SWING, _TORSO
    names = model.description.point_names
    hip = names.index("hip")
    return tuple(names[:hip + 1]), ("hip", *names[hip + 2:]), ("hip", "torso_top")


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
    stance, swing, torso = _chains(model)
    for chain, color in ((stance, color_stance), (swing, color_swing), (torso, color_torso)):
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
    _savefig(fig, path, 120)
    plt.close(fig)
    return path


def _finish(ax, xlabel: str, ylabel: str, title: str) -> None:
    """Labels, grid and legend of a single-axis figure."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def _savefig(fig, path: Path, dpi: int) -> None:
    """fig to path whole or not at all (files.py)."""
    write_with(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=Path(path).suffix.lstrip(".") or "png"))


def _save(fig, path: Path) -> Path:
    plt = _pyplot()
    fig.tight_layout()
    _savefig(fig, path, 110)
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
    _finish(ax, "θ [rad]", "angle [rad]", "Virtual constraints h_d(θ) over one step")
    paths["constraints"] = _save(fig, outdir / f"{prefix}_constraints.png")

    fig, ax = plt.subplots(figsize=(6, 3.8))
    for i in range(4):
        ax.plot(t, d["u"][:, i], label=["u1 stance hip", "u2 swing hip", "u3 stance knee", "u4 swing knee"][i])
    _finish(ax, "t [s]", "torque [N m]", "Joint torques on the periodic orbit")
    paths["torques"] = _save(fig, outdir / f"{prefix}_torques.png")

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
    _savefig(fig, paths["ground_reaction"], 110)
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
    _savefig(fig, paths["snapshots"], 110)
    plt.close(fig)
    return paths


def tracking_errors(controller, q: np.ndarray, dq: np.ndarray) -> dict:
    """Per-sample q~ (= y), p~ (IDA-PBC only, NaN for the others) and the Lyapunov value,
    evaluated by the controller itself at the recorded states."""
    outs = [controller.compute(qi, dqi) for qi, dqi in zip(q, dq)]
    p_tilde = np.array([o.p_tilde for o in outs]).reshape(len(outs), 4)
    if controller.name != "ida-pbc":
        p_tilde[:] = np.nan
    return {"q_tilde": np.array([o.y for o in outs]).reshape(len(outs), 4), "p_tilde": p_tilde,
            "lyapunov": np.array([o.lyapunov for o in outs])}


def _first_steps(result, n_steps: int) -> np.ndarray:
    return result.step < n_steps


def _step_markers(ax, result, n_steps: int):
    for s in result.steps[:n_steps]:
        ax.axvline(s["t_impact"], color="0.8", lw=0.8, zorder=0)


LYAPUNOV_NAME = {"ida-pbc": "H_d", "pbc": "V", "io-lin": "|y|²"}
# Units of the Lyapunov values: H_d = |w1|²/2 + |w2|²/2 mixes rad² and momenta in the T-scaled
# coordinates (rad²), V is an energy (J), |y|² is rad².
LYAPUNOV_UNIT = {"ida-pbc": "rad²", "pbc": "J", "io-lin": "rad²"}


def _integer_ticks(ax) -> None:
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def _note_fall(fig, result) -> None:
    """A run that did not complete says so on its figure (and what exists is drawn)."""
    if result.status != "completed":
        end = result.t[-1] if len(result.t) else 0.0
        fig.text(0.5, 0.01, f"{result.status} at t = {end:.3f} s after {len(result.steps)} "
                 f"step{'s' if len(result.steps) != 1 else ''}: {result.reason}", ha="center", va="bottom",
                 fontsize=8, color="tab:red", wrap=True)


def lyapunov_figure(result, lyapunov: np.ndarray, path: Path, title: str, n_steps_shown: int = 4) -> Path:
    """(a) the Lyapunov value over the first steps, log scale; (b) its value right before and right
    after every impact. The paper's Figs. 4, 7 and 8."""
    plt = _pyplot()
    lname = LYAPUNOV_NAME.get(result.controller, "Lyapunov")
    unit = LYAPUNOV_UNIT.get(result.controller, "")
    sel = _first_steps(result, n_steps_shown)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    axes[0].semilogy(result.t[sel], np.maximum(lyapunov[sel], 1e-30), color="tab:blue")
    _step_markers(axes[0], result, n_steps_shown)
    axes[0].set_xlabel("t [s]")
    axes[0].set_ylabel(f"{lname} [{unit}]" if unit else lname)
    axes[0].set_title(f"(a) {lname}, first {n_steps_shown} steps")
    idx = np.arange(1, len(result.steps) + 1)
    after = [max(s["lyapunov_at_impact"], 1e-30) for s in result.steps]
    before = [max(s["lyapunov_before_impact"], 1e-30) for s in result.steps]
    axes[1].semilogy(idx, after, "o-", color="tab:blue", label="right after the impact")
    axes[1].semilogy(idx, before, "s--", color="tab:orange", ms=4, label="right before")
    axes[1].set_xlabel("impact")
    axes[1].set_ylabel(f"{lname} [{unit}]" if unit else lname)
    axes[1].set_title(f"(b) {lname} at each impact")
    if result.steps:
        axes[1].legend(fontsize=8)
    else:
        axes[1].text(0.5, 0.5, "no impact: the run ended before the first", ha="center", transform=axes[1].transAxes)
        axes[1].set_xticks([])
        axes[1].set_yticks([])
    _integer_ticks(axes[1])
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    _note_fall(fig, result)
    _savefig(fig, path, 110)
    plt.close(fig)
    return Path(path)


def case_study_figures(result, controller, model: Model, outdir: Path, prefix: str = "",
                       n_steps_shown: int = 4, title: str = "") -> dict:
    """The paper's figures for one run: limit cycles of q1 and q5 (Fig. 2), step period and length
    (Fig. 3), the Lyapunov value in swing and at impacts (Fig. 4; Fig. 7/8 for case study II), q~
    (Fig. 5) and p~ (Fig. 6, IDA-PBC). Returns {name: path}."""
    from ._core import ZeroDynamics

    plt = _pyplot()
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    gait = controller.gait
    orbit = ZeroDynamics(model, gait, 64).sample(401)
    err = tracking_errors(controller, result.q, result.dq)
    lname = LYAPUNOV_NAME.get(result.controller, "Lyapunov")
    head = (title + ": ") if title else ""
    paths = {}

    def save(fig, name):
        fig.tight_layout(rect=(0, 0.05, 1, 1))
        _note_fall(fig, result)
        paths[name] = outdir / f"{prefix}{name}.png"
        _savefig(fig, paths[name], 110)
        plt.close(fig)

    # Fig. 2: limit cycles
    fig, axes = plt.subplots(1, 2, figsize=(9, 4))
    for ax, j, lab in ((axes[0], 0, "q1"), (axes[1], 4, "q5")):
        ax.plot(result.q[:, j], result.dq[:, j], color="tab:blue", lw=0.8, label="simulation")
        ax.plot(orbit["q"][:, j], orbit["dq"][:, j], "r:", lw=2, label="target orbit")
        ax.plot(result.q[0, j], result.dq[0, j], "o", color="tab:green", label="initial condition")
        ax.set_xlabel(f"{lab} [rad]")
        ax.set_ylabel(f"d{lab}/dt [rad/s]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{head}limit cycles of q1 and q5 ({result.controller})")
    save(fig, "fig2_limit_cycles")

    # Fig. 3: period and length per step, as deviations from the gait's (they are tiny after a few steps)
    idx = np.arange(1, len(result.steps) + 1)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    axes[0].bar(idx, [1e3 * (s["period"] - gait.period) for s in result.steps], color="tab:blue")
    axes[0].set_ylabel(f"T − {gait.period:.3g} s [ms]")
    axes[1].bar(idx, [1e3 * (s["length"] - gait.step_length) for s in result.steps], color="tab:blue")
    axes[1].set_ylabel(f"S − {gait.step_length:.3g} m [mm]")
    for ax in axes:
        ax.axhline(0.0, color="r", lw=1.2)
        ax.set_xlabel("step")
        ax.grid(alpha=0.3, axis="y")
        _integer_ticks(ax)
        if not result.steps:
            ax.text(0.5, 0.5, "no completed step", ha="center", transform=ax.transAxes)
            ax.set_xticks([])
    fig.suptitle(f"{head}step period and length ({result.controller})")
    save(fig, "fig3_period_length")

    # Fig. 4: Lyapunov value in swing (first steps) and at every impact
    paths["fig4_lyapunov"] = lyapunov_figure(result, err["lyapunov"], outdir / f"{prefix}fig4_lyapunov.png",
                                             f"{head}{lname} ({result.controller})", n_steps_shown)
    sel = _first_steps(result, n_steps_shown)

    # Figs. 5 and 6: q~ and p~
    for name, key, sym in (("fig5_q_tilde", "q_tilde", "q̃"), ("fig6_p_tilde", "p_tilde", "p̃")):
        data = err[key]
        if np.all(np.isnan(data)):
            continue
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        for i in range(4):
            axes[0].plot(result.t[sel], data[sel, i], lw=1, label=f"{sym}{i + 1}")
        _step_markers(axes[0], result, n_steps_shown)
        axes[0].set_xlabel("t [s]")
        axes[0].set_ylabel(f"{sym} [{'rad' if key == 'q_tilde' else 'T-scaled momentum'}]")
        axes[0].set_title(f"(a) {sym}, first {n_steps_shown} steps")
        axes[0].legend(fontsize=8)
        # norm at each impact (post-impact sample: the first sample of each new step)
        post = [np.flatnonzero(result.step == k + 1)[0] for k in range(len(result.steps)) if np.any(result.step == k + 1)]
        axes[1].semilogy(np.arange(1, len(post) + 1), np.maximum(np.linalg.norm(data[post], axis=1), 1e-30), "o-")
        axes[1].set_xlabel("impact")
        axes[1].set_ylabel(f"|{sym}|")
        _integer_ticks(axes[1])
        axes[1].set_title(f"(b) |{sym}| right after each impact")
        for ax in axes:
            ax.grid(alpha=0.3)
        fig.suptitle(f"{head}{sym} ({result.controller})")
        save(fig, name)
    return paths


def robot_walk_figure(results: Dict[str, object], gait, path: Path, title: str = "") -> Path:
    """Walks of any robot, one curve a controller: (a) each step's period and (b) length against the
    gait's, (c) the controller's Lyapunov value at the start of each step, log scale. `results`:
    controller name -> SimulationResult (or one SimulationResult)."""
    plt = _pyplot()
    if not isinstance(results, dict):
        results = {results.controller: results}
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for name, r in results.items():
        k = [s["index"] + 1 for s in r.steps]
        axes[0].plot(k, [s["period"] for s in r.steps], "-o", ms=3, label=name)
        axes[1].plot(k, [s["length"] for s in r.steps], "-o", ms=3, label=name)
        axes[2].semilogy(k, np.maximum([s["lyapunov_at_impact"] for s in r.steps], 1e-300), "-o", ms=3, label=name)
        _note_fall(fig, r)
    axes[0].axhline(gait.period, color="0.4", ls="--", lw=1, label="gait")
    axes[1].axhline(gait.step_length, color="0.4", ls="--", lw=1, label="gait")
    for ax, ylabel, what in ((axes[0], "period [s]", "(a) step period"), (axes[1], "length [m]", "(b) step length"),
                             (axes[2], "value after the impact", "(c) Lyapunov value")):
        _finish(ax, "step", ylabel, what)
        _integer_ticks(ax)
    for ax in axes[:2]:
        ax.ticklabel_format(axis="y", useOffset=False)
    fig.suptitle(title or f"{gait.robot.name}: {len(results)} controller{'s' if len(results) != 1 else ''}, "
                          f"gait T = {gait.period:g} s, S = {gait.step_length:g} m")
    return _save(fig, Path(path))


def success_rate_figure(rates: dict, path: Path, title: str = "Monte-Carlo robustness") -> Path:
    """Success rate against the uncertainty fraction, one line per (controller, gain)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for key in sorted({(c, g) for c, g, _ in rates}, key=str):
        xs = sorted(f for c, g, f in rates if (c, g) == key)
        label = key[0] + (f" (gain {key[1]})" if key[1] not in ("", None) else "")
        ax.plot(np.array(xs) * 100, [100 * rates[(key[0], key[1], f)] for f in xs], "o-", label=label)
    ax.set_xlabel("model uncertainty δ [%]")
    ax.set_ylabel("success rate [%]")
    ax.set_ylim(-5, 105)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    _savefig(fig, path, 110)
    plt.close(fig)
    return Path(path)


def ideal_vs_real_figure(rates: Dict[str, dict], path: Path, title: str) -> Path:
    """Success rate against δ, one panel per controller, a line per condition set
    ({label: {(controller, gain, fraction): rate}})."""
    plt = _pyplot()
    controllers = sorted({c for r in rates.values() for c, _, _ in r}, key=str)
    fig, axes = plt.subplots(1, len(controllers), figsize=(3.2 * len(controllers), 3.4), sharey=True, squeeze=False)
    for ax, c in zip(axes[0], controllers):
        for (label, r), style in zip(rates.items(), ("o-", "s--", "^:")):
            xs = sorted(f for cc, _, f in r if cc == c)
            ax.plot(np.array(xs) * 100, [100 * r[(c, next(g for cc, g, ff in r if cc == c), f)] for f in xs], style,
                    label=label)
        ax.set_title(c)
        ax.set_xlabel("model uncertainty δ [%]")
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success rate [%]")
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    return _save(fig, Path(path))


def rigid_vs_soft_figure(walks: Sequence[dict], gait, path: Path) -> Path:
    """Step periods and lengths on the rigid simulator (solid) and on MuJoCo (dashed), per law,
    from each start (contact_study's walks)."""
    plt = _pyplot()
    starts = list(dict.fromkeys(w["start"] for w in walks))
    laws = list(dict.fromkeys(w["controller"] for w in walks))
    fig, axes = plt.subplots(len(starts), 2, figsize=(9, 3.2 * len(starts)), sharex=True, squeeze=False)
    colors = dict(zip(laws, ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")))
    for row, start in zip(axes, starts):
        for w in walks:
            if w["start"] != start:
                continue
            style = "-o" if w["simulator"] == "rigid" else "--s"
            k = np.arange(1, len(w["periods"]) + 1)
            row[0].plot(k, w["periods"], style, color=colors[w["controller"]], ms=3,
                        label=f"{w['controller']}, {w['simulator']}")
            row[1].plot(k, w["lengths"], style, color=colors[w["controller"]], ms=3)
        row[0].axhline(gait.period, color="k", lw=0.8)
        row[1].axhline(gait.step_length, color="k", lw=0.8)
        row[0].set_ylabel(f"from the {start}\nperiod T [s]")
        row[1].set_ylabel("length S [m]")
        for ax in row:
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("step")
    axes[0][0].legend(fontsize=7, ncol=2)
    fig.suptitle("Rigid impacts (solid) against MuJoCo's soft contact (dashed)", fontsize=10)
    return _save(fig, Path(path))


def gain_map_figure(rates: dict, controller: str, path: Path, gain_label: str = "R1 = R2 = r", draws: int = 0,
                    note: str = "") -> Path:
    """Success rate over (gain, uncertainty) for one controller, as a heat map; each cell's text
    in black or white, whichever reads on its colour; `draws` per cell and a `note` under it."""
    plt = _pyplot()
    gains = sorted({g for c, g, _ in rates if c == controller})
    fracs = sorted({f for c, _, f in rates if c == controller})
    grid = np.array([[rates.get((controller, g, f), np.nan) for f in fracs] for g in gains])
    fig, ax = plt.subplots(figsize=(6, 3.8))
    im = ax.imshow(100 * grid, origin="lower", aspect="auto", cmap="viridis", vmin=0, vmax=100)
    ax.set_xticks(range(len(fracs)), [f"{100 * f:.0f}" for f in fracs])
    ax.set_yticks(range(len(gains)), [f"{g:g}" for g in gains])
    for i in range(len(gains)):
        for j in range(len(fracs)):
            light = not np.isnan(grid[i, j]) and grid[i, j] > 0.6  # viridis is light (yellow) at the top
            ax.text(j, i, f"{100 * grid[i, j]:.0f} %", ha="center", va="center", color="k" if light else "w",
                    fontsize=9, fontweight="bold")
    ax.set_xlabel("model uncertainty δ [%]")
    ax.set_ylabel(gain_label)
    ax.set_title(f"{controller}: success rate" + (f", {draws} draw{'s' if draws != 1 else ''} per cell" if draws else ""))
    fig.colorbar(im, ax=ax, label="success [%]")
    fig.tight_layout(rect=(0, 0.08 if note else 0, 1, 1))
    if note:
        fig.text(0.5, 0.01, note, ha="center", va="bottom", fontsize=7, wrap=True)
    _savefig(fig, path, 110)
    plt.close(fig)
    return Path(path)


def walking_animation(result, model, path: Path, fps: int = 25, seconds: Optional[float] = None) -> Path:
    """GIF of the robot walking (world frame: the stance foot advances at every impact)."""
    plt = _pyplot()
    from PIL import Image

    t = result.t
    end = t[-1] if seconds is None else min(t[-1], seconds)
    frames = np.searchsorted(t, np.arange(0.0, end, 1.0 / fps))
    foot_x = result.hip_x - np.array([model.hip(q)[0] for q in result.q])
    fig, ax = plt.subplots(figsize=(7, 3.2))
    fig.subplots_adjust(bottom=0.18)  # room for the x label
    ax.axhline(0, color="k", lw=1)
    ax.set_ylim(-0.05, 1.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    # The three chains are drawn once and moved (redrawing them frame by frame costs 5x as much).
    stance, swing, torso = _chains(model)
    chains = [(chain, ax.plot([], [], "-o", color=color, lw=3, ms=4)[0])
              for chain, color in ((stance, "tab:blue"), (swing, "tab:red"), (torso, "0.3"))]

    def draw(k):
        i = frames[k]
        pts = model.points(result.q[i])
        for chain, line in chains:
            line.set_data([pts[n][0] + foot_x[i] for n in chain], [pts[n][1] for n in chain])
        ax.set_xlim(foot_x[i] - 1.0, foot_x[i] + 1.5)
        ax.set_title(f"{result.controller}: t = {t[i]:.2f} s, step {result.step[i] + 1} of {len(result.steps)}")

    images = []
    for k in range(len(frames)):  # one render per frame (FuncAnimation renders each twice)
        draw(k)
        fig.canvas.draw()
        images.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3]).quantize(64))
    plt.close(fig)
    write_with(path, lambda tmp: images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                                                duration=round(1000 / fps), loop=0))
    return Path(path)
