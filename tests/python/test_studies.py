"""Uncertainty protocol, Dask sweeps and `bipedpbc reproduce --quick`."""
import csv
import json
import re

import numpy as np
import pytest

import bipedpbc as bp
from bipedpbc.reproduce import reproduce
from bipedpbc.studies import SweepSpec, cluster, judge, run_case, save_table, success_rates, sweep

FIELDS = [("torso", "mass"), ("femur", "mass"), ("tibia", "mass"), ("torso", "inertia"), ("femur", "inertia"),
          ("tibia", "inertia"), ("torso", "com"), ("femur", "com"), ("tibia", "com"),
          ("torso", "length"), ("femur", "length"), ("tibia", "length")]


def splitmix64_units(seed, n):
    """Independent splitmix64 (docs/uncertainty.md): n uniform numbers in [0, 1)."""
    mask, state, out = (1 << 64) - 1, seed, []
    for _ in range(n):
        state = (state + 0x9E3779B97F4A7C15) & mask
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        z ^= z >> 31
        out.append((z >> 11) * 2.0**-53)
    return out


def field(p, link, name):
    return getattr(getattr(p, link), name)


@pytest.mark.parametrize("distribution", ["signs", "uniform"])
@pytest.mark.parametrize("lengths", [False, True])
def test_perturbation_follows_the_protocol(distribution, lengths):
    base, frac, seed = bp.Parameters.rabbit(), 0.3, 12345
    p = base.perturbed(frac, seed, distribution, lengths)
    units = splitmix64_units(seed, 12)
    for i, (link, name) in enumerate(FIELDS):
        if i >= 9 and not lengths:
            expected = field(base, link, name)
        else:
            s = (-1.0 if units[i] < 0.5 else 1.0) if distribution == "signs" else 2 * units[i] - 1
            expected = field(base, link, name) * (1 + frac * s)
        assert field(p, link, name) == pytest.approx(expected, rel=1e-15), (link, name)
    assert p.gravity == base.gravity
    q = base.perturbed(frac, seed, distribution, lengths)
    assert all(field(p, l, n) == field(q, l, n) for l, n in FIELDS)  # deterministic
    r = base.perturbed(frac, seed + 1, distribution, lengths)
    assert any(field(p, l, n) != field(r, l, n) for l, n in FIELDS)


def test_perturbation_rejects_bad_input():
    p = bp.Parameters.rabbit()
    for frac in (-0.1, 1.0, float("nan")):
        with pytest.raises(bp.Error, match="fraction"):
            p.perturbed(frac, 1)
    with pytest.raises(ValueError, match="distribution"):
        p.perturbed(0.1, 1, "gauss")


def test_run_case_row_and_judge():
    row = run_case("ida-pbc", 0.0, 1, steps=20)
    assert row["status"] == "completed" and row["steps"] == 20 and row["success"]
    assert row["period_error"] < 0.02 and row["lyapunov_settled"]
    gait = bp.Gait.default()
    assert not judge([], 20, gait)["success"]
    bad = [{"period": 0.6, "length": 0.4, "lyapunov_at_impact": 1e-6}] * 20
    assert not judge(bad, 20, gait)["success"]


def test_run_case_with_explicit_gains_returns_its_run():
    """Case study II's use: gains by name, and the recorded run and controller beside the row
    (recording does not change the row)."""
    kwargs = dict(gains={"Kp": 400.0, "Kd": 40.0}, steps=3)
    row, result, controller = run_case("pbc", 0.1, 1, return_result=True, **kwargs)
    assert row == run_case("pbc", 0.1, 1, **kwargs)
    np.testing.assert_array_equal(controller.Kp, 400.0 * np.eye(4))
    assert controller.model.parameters.torso.mass != bp.Parameters.rabbit().torso.mass  # the wrong model
    assert (result.status, len(result.steps)) == (row["status"], row["steps"]) and len(result.t) > 100
    assert row["lyapunov_last"] == result.steps[-1]["lyapunov_at_impact"]
    with pytest.raises(ValueError, match="gain or gains"):
        run_case("pbc", 0.4, 1, gain=200.0, gains={"Kp": 1.0})
    invalid = run_case("ida-pbc", 0.7, 2025, return_result=True)  # tibia CoM pushed off the link
    assert invalid[0]["status"] == "invalid_model" and invalid[1:] == (None, None)


def heavier_torso(factor=1.1) -> str:
    d = json.loads(bp.Parameters.rabbit().to_json())
    d["torso"]["mass"] *= factor
    return json.dumps(d)


def test_run_case_walks_the_plant_it_is_given():
    """plant_json: the plant is that robot, the controller keeps the gait's model."""
    gait = bp.Gait.default()
    row, result, c = run_case("ida-pbc", 0.0, 1, steps=3, plant_json=heavier_torso(), return_result=True)
    plant = bp.Model(bp.Parameters.from_json(heavier_torso()))
    direct = bp.simulate(bp.make_controller("ida-pbc", bp.Model(gait.parameters), gait),
                         *bp.off_orbit_state(plant, gait), plant=plant, steps=3)
    np.testing.assert_array_equal(result.q, direct.q)
    assert c.model.parameters.torso.mass == gait.parameters.torso.mass
    assert row["period_error"] != run_case("ida-pbc", 0.0, 1, steps=3)["period_error"]


def test_sweep_cases_carry_the_gait_and_the_plant():
    spec = SweepSpec(fractions=(0.0,), draws=1, gait_json="G", plant_json="P")
    assert all(c["gait_json"] == "G" and c["plant_json"] == "P" for c in spec.cases())


@pytest.fixture(scope="module")
def small_sweep():
    spec = SweepSpec(controllers=("ida-pbc", "pbc"), fractions=(0.0, 0.3), draws=2, steps=20)
    with cluster(workers=2) as client:
        return spec, sweep(spec, client=client, progress=False)


def test_sweep_on_a_local_cluster(small_sweep, tmp_path):
    spec, rows = small_sweep
    cases = spec.cases()
    assert len(rows) == len(cases) == 8
    for row, case in zip(rows, cases):  # the rows come back in the order of the cases
        assert (row["controller"], row["fraction"], row["seed"]) == (case["controller"], case["fraction"], case["seed"])
        assert row["status"] in ("completed", "fell", "invalid_impact", "solver_failure", "invalid_model")
    # each row equals the same case run here, outside Dask
    direct = run_case(**cases[-1])
    assert {k: direct[k] for k in ("status", "steps", "success")} == {k: rows[-1][k] for k in ("status", "steps", "success")}
    rates = success_rates(rows)
    assert rates[("ida-pbc", "", 0.0)] == 1.0 and rates[("pbc", "", 0.0)] == 1.0
    path = save_table(rows, tmp_path / "t.csv")
    with open(path) as f:
        table = list(csv.DictReader(f))
    assert len(table) == 8 and table[0]["controller"] == "ida-pbc"


def test_a_sweep_without_a_client_runs_on_threads_and_gives_the_clusters_table(small_sweep, tmp_path, monkeypatch):
    """With no client or scheduler no cluster is started; the table is the cluster's, byte for byte,
    on one thread or two (a rerun with the same seed, and the same numbers whatever the scheduler)."""
    spec, rows = small_sweep
    import distributed
    monkeypatch.setattr(distributed, "LocalCluster", None)  # would fail if a cluster were started
    a = save_table(rows, tmp_path / "a.csv").read_bytes()
    for n in (1, 2):
        again = sweep(spec, workers=n, progress=False)
        assert save_table(again, tmp_path / f"b{n}.csv").read_bytes() == a


def test_a_sweep_says_what_failed_and_refuses_bad_workers():
    with pytest.raises(ValueError, match="start must be one of"):
        sweep(SweepSpec(controllers=("ida-pbc",), fractions=(0.0,), draws=4, start="nowhere"), workers=2,
              progress=False)
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="workers must be a positive integer"):
            sweep(SweepSpec(fractions=(0.0,), draws=1), workers=bad, progress=False)
    assert len(sweep(SweepSpec(controllers=("pd",), fractions=(0.0,), draws=1, steps=1), workers=np.int64(2),
                     progress=False)) == 1


def test_sweep_on_an_existing_scheduler_gives_the_same_table(small_sweep, tmp_path):
    """By address, as `bipedpbc reproduce --scheduler` does; cluster() closes only its client."""
    spec, rows = small_sweep
    with cluster(workers=1) as running:  # stands for a scheduler started elsewhere
        again = sweep(spec, scheduler=running.scheduler.address, progress=False)
        with cluster(running.scheduler.address) as client:
            pass
        assert client.status == "closed" and running.status == "running"
    assert running.status == "closed"
    a = save_table(rows, tmp_path / "a.csv").read_bytes()
    assert save_table(again, tmp_path / "b.csv").read_bytes() == a


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    (out / "notes.txt").write_text("a file of the user's, not of the run\n")
    report = reproduce(out, quick=True, workers=2, say=lambda s: None)
    return out, report


def test_reproduce_manifest_lists_exactly_what_the_run_wrote(quick):
    out, _ = quick
    listed = json.loads((out / "manifest.json").read_text())["files"]
    present = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    assert "notes.txt" not in listed and "notes.txt" in present
    assert listed == [p for p in present if p not in ("notes.txt", "manifest.json")]


def test_reproduce_quick_writes_every_promised_file(quick):
    out, report = quick
    assert report == out / "report.md"
    promised = ["report.md", "summary.json", "walking.gif", "sweeps/success_rate.csv", "sweeps/success_rate.png",
                "sweeps/gain_map.csv", "sweeps/gain_map.png", "case_study_2/fig7_ida_pbc_40.png",
                "case_study_2/fig8_pbc_40.png"]
    promised += [f"case_study_1/cs1_ida-pbc_{f}.png" for f in
                 ("fig2_limit_cycles", "fig3_period_length", "fig4_lyapunov", "fig5_q_tilde", "fig6_p_tilde")]
    for f in promised:
        assert (out / f).is_file() and (out / f).stat().st_size > 200, f
    from PIL import Image
    with Image.open(out / "walking.gif") as gif:  # the whole 20-step walk (about 10 s)
        assert gif.n_frames * gif.info["duration"] / 1000 > 20 * 0.45
    # every image the report shows exists
    for ref in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report.read_text()):
        assert (out / ref).is_file(), ref


def test_reproduce_report_numbers_match_the_summary(quick):
    out, report = quick
    text = report.read_text()
    summary = json.loads((out / "summary.json").read_text())
    for name, entry in summary["case_study_1"]["controllers"].items():
        assert f"| {name} | {entry['poincare']['spectral_radius']:.6f} |" in text
    rate = summary["sweep"]["rates"]
    with open(out / "sweeps" / "success_rate.csv") as f:
        table = list(csv.DictReader(f))
    for key, value in rate.items():
        c, g, frac = key.split("|")
        rows = [r for r in table if r["controller"] == c and abs(float(r["fraction"]) - float(frac)) < 1e-12]
        assert np.mean([r["success"] == "True" for r in rows]) == pytest.approx(value)
        assert f"{100 * value:.0f} %" in text
    cs1 = summary["case_study_1"]["controllers"]["ida-pbc"]["continuous"]
    assert f"fitted rate {cs1['decay_rate_first_step']:.2f}/s" in text


def test_reproduce_real_robot_section_comes_from_the_run(quick):
    out, report = quick
    text = report.read_text()
    section = text[text.index("## Under real-robot conditions"):text.index("## Full-order stability")]
    real = json.loads((out / "summary.json").read_text())["real_robot"]
    assert (out / "real_robot" / "success_ideal_vs_real.png").stat().st_size > 1000
    with open(out / "real_robot" / "real_robot_runs.csv") as f:
        runs = list(csv.DictReader(f))
    assert len(runs) == len(real["ablations"]) + len(real["case_study_2"])
    for row in real["ablations"]:  # every cell of the two ablation tables is one run of the table
        if row["status"] == "completed":
            cell = f"{row['steps']} steps, {row['peak_torque']:.0f} N m, {row['peak_friction_ratio']:.2f}"
        else:
            cell = f"fell in step {row['steps'] + 1}: "
        assert cell in section, cell
    assert f"{1000 * real['conditions']['encoder_resolution']:.2f} rad/s" in section
    for key, value in real["rates"]["real"].items():
        assert f"→ {100 * value:.0f} %" in section
    # the ideal robot with the same ablation code walks from the orbit: the study can tell them apart
    assert all(r["status"] == "completed" for r in real["ablations"] if r["label"] == "ideal")


def test_run_case_takes_real_robot_conditions_and_a_start():
    from bipedpbc.studies import run_case

    limited = run_case("ida-pbc", 0.0, 0, steps=2, start="orbit", conditions={"torque_limit": 15.0})
    assert limited["status"] == "completed" and limited["peak_torque"] <= 15.0 and limited["saturated_fraction"] > 0
    assert limited["conditions"] == "torque_limit=15" and limited["start"] == "orbit"
    ideal = run_case("ida-pbc", 0.0, 0, steps=2, start="orbit")
    assert ideal["peak_torque"] > 15.0 and ideal["saturated_fraction"] == 0.0 and ideal["conditions"] == ""
    with pytest.raises(ValueError, match="start must be one of case-study, orbit"):
        run_case("ida-pbc", 0.0, 0, start="standing")
    with pytest.raises(bp.Error, match="delay_samples"):
        run_case("ida-pbc", 0.0, 0, conditions={"delay_samples": 99})


def test_reproduce_soft_contact_section_comes_from_the_run(quick):
    out, report = quick
    text = report.read_text()
    soft = json.loads((out / "summary.json").read_text())["soft_contact"]
    if not soft["available"]:
        assert "Not run: the `mujoco` package is not installed" in text
        return
    section = text[text.index("## Rigid against soft contact"):text.index("## Full-order stability")]
    assert (out / "soft_contact" / "rigid_vs_soft.png").stat().st_size > 1000
    for w in soft["walks"]:
        if w["simulator"] == "mujoco" and w["status"] == "completed":
            assert f"T {np.mean(w['periods'][-5:]):.4f} s, S {np.mean(w['lengths'][-5:]):.4f} m" in section
    for w in soft["softness"]:
        assert f"| {w['controller']} | {1000 * w['time_constant']:g} ms |" in section


def test_every_json_reproduce_writes_is_strict(quick):
    out, _ = quick
    files = list(out.rglob("*.json"))
    assert out / "manifest.json" in files and out / "summary.json" in files
    for f in files:
        json.loads(f.read_text(), parse_constant=lambda c: pytest.fail(f"{f} holds {c}"))
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] and "report.md" in manifest["files"] and "summary.json" in manifest["files"]


def test_summary_paths_are_relative_to_the_results_folder(quick):
    """A moved results folder still points at its files, and two runs into two folders agree:
    every string in summary.json that names a file is relative to the folder and names a file in it."""
    out, _ = quick

    def strings(v):
        if isinstance(v, dict):
            for x in v.values():
                yield from strings(x)
        elif isinstance(v, list):
            for x in v:
                yield from strings(x)
        elif isinstance(v, str):
            yield v

    text = (out / "summary.json").read_text()
    assert str(out) not in text
    paths = [p for p in strings(json.loads(text)) if p.endswith((".png", ".csv", ".gif", ".npz", ".json"))]
    assert len(paths) >= 10  # case studies I and II, the real-robot tables and figure, the soft contact's
    for p in paths:
        assert not p.startswith("/") and (out / p).is_file(), p


def test_report_links_every_figure_and_says_why_a_run_fell(quick):
    out, report = quick
    text = report.read_text()
    for png in out.rglob("*.png"):
        assert f"]({png.relative_to(out).as_posix()})" in text, png
    assert "after 1 steps" not in text and "completed (completed" not in text
