"""The kinematic model beside MuJoCo on the presets and the committed study's seed-7 best gaits (docs/robot.md).

    nice -n 10 .venv/bin/python docs/robot/make.py        # writes docs/robot/physics.csv (a few minutes)

Every gait walks ``CYCLES`` cycles in the model and, on the same servo increments, in MuJoCo
(``hexlab.physics.compare_physics``) under each of :data:`SETTINGS`: MuJoCo's defaults, other
foot friction, stiff and soft servos. One row per (gait, setting): the model's and MuJoCo's
forward (dy) and sideways (dx) travel, heading change, mean height and range, stance-foot
slip, whether MuJoCo fell, increments per cycle and MuJoCo's wall time per cycle. The
functions below render docs/robot.md's tables and figures from the CSV (hexlab.docblocks).
"""

from __future__ import annotations

import sys
from functools import lru_cache
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
CSV = HERE / "physics.csv"
CYCLES = 3
SEED = 7  # the study's run whose best gait stands for each strategy
PRESETS = ("tripod", "ripple", "wave", "stand")
STRATEGIES = ("distance", "target", "bounded", "paper")
#: name -> (label in the tables, PhysicsOptions overrides)
SETTINGS: dict[str, tuple[str, dict]] = {
    "default": ("μ 1.0", {}),
    "mu_0.3": ("μ 0.3", {"friction": 0.3}),
    "mu_0.6": ("μ 0.6", {"friction": 0.6}),
    "mu_2.0": ("μ 2.0", {"friction": 2.0}),
    "stiff": ("stiff servos (kp 200, 3 N·m)", {"servo_kp": 200.0, "servo_torque_nm": 3.0}),
    "soft": ("soft servos (kp 20)", {"servo_kp": 20.0}),
}
#: The gaits the settings table shows (all gaits get every setting in the CSV).
SWEPT = ("tripod", "wave", "evolved: paper", "evolved: distance")


def gaits(records: Path = ROOT / "docs" / "study" / "records"):
    """(label, gait): the presets, then each strategy's seed-7 best gait of the committed study."""
    import hexlab

    out = [(name, hexlab.load_preset(name)) for name in PRESETS]
    out += [(f"evolved: {s}", hexlab.load_gait(records / f"{s}-seed{SEED:03d}" / "best_gait.json")) for s in STRATEGIES]
    return out


def measure(label: str, gait, setting: str) -> dict:
    """One row: the model and MuJoCo on ``gait`` under ``setting``."""
    import hexlab
    from hexlab.physics import compare_physics

    robot = hexlab.default_robot()
    result = compare_physics(robot, gait, cycles=CYCLES, **SETTINGS[setting][1])
    m, p = result["model"], result["physics"]
    per_cycle = int(hexlab.evaluate_gaits(robot, gait.states).increments[0])
    return {"gait": label, "setting": setting, "increments_per_cycle": per_cycle,
            **{f"model_{k}": v for k, v in m.items()}, **{f"physics_{k}": v for k, v in p.items()},
            "wall_s_per_cycle": result["wall_time_per_cycle_s"]}


def compute() -> pd.DataFrame:
    rows = []
    for label, gait in gaits():
        for setting in SETTINGS:
            rows.append(measure(label, gait, setting))
            print(rows[-1]["gait"], setting, f"{rows[-1]['physics_dy_mm']:.1f}", flush=True)
    return pd.DataFrame(rows)


# ------------------------------------------------------------------ docs/robot.md's generated blocks


@lru_cache(maxsize=None)
def _table(csv: Path) -> pd.DataFrame:
    return pd.read_csv(csv)


def comparison(csv: Path) -> str:
    """The model beside MuJoCo at MuJoCo's defaults, one row per gait."""
    t = _table(csv)
    t = t[t["setting"] == "default"]
    head = ["gait", "inc/cycle", "model dy", "MuJoCo dy", "ratio", "model dx", "MuJoCo dx", "model dψ", "MuJoCo dψ",
            "model h", "MuJoCo h (range)", "slip model / MuJoCo", "fell", "s/cycle"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in t.iterrows():
        moves = abs(r["model_dy_mm"]) > 1.0
        cells = [r["gait"], f"{r['increments_per_cycle']}", f"{r['model_dy_mm']:.1f}", f"{r['physics_dy_mm']:.1f}",
                 f"{r['physics_dy_mm'] / r['model_dy_mm']:.2f}" if moves else "–", f"{r['model_dx_mm']:.1f}",
                 f"{r['physics_dx_mm']:.1f}", f"{r['model_heading_change_deg']:.1f}",
                 f"{r['physics_heading_change_deg']:.1f}", f"{r['model_height_mean_mm']:.1f}",
                 f"{r['physics_height_mean_mm']:.1f} ({r['physics_height_range_mm']:.1f})",
                 f"{r['model_foot_slip_mm']:.0f} / {r['physics_foot_slip_mm']:.0f}", "yes" if r["physics_fell"] else "no",
                 f"{r['wall_s_per_cycle']:.2f}" if r["increments_per_cycle"] else "–"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def sensitivity(csv: Path) -> str:
    """MuJoCo's forward dy of the swept gaits under every setting, the model's in brackets."""
    t = _table(csv).set_index(["gait", "setting"])
    head = ["gait (model dy)", *[SETTINGS[s][0] for s in SETTINGS]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for gait in SWEPT:
        model = t.loc[(gait, "default"), "model_dy_mm"]
        lines.append(f"| {gait} ({model:.0f}) | " + " | ".join(f"{t.loc[(gait, s), 'physics_dy_mm']:.0f}"
                                                              for s in SETTINGS) + " |")
    return "\n".join(lines)


def _regular(t: pd.DataFrame) -> pd.DataFrame:
    return t[t["gait"].isin(["tripod", "ripple", "wave"])]


def presets_ratio(csv: Path) -> str:
    """The presets' MuJoCo / model distance ratio at MuJoCo's defaults, inline (e.g. ``0.73-0.76``)."""
    from hexlab.docblocks import span

    t = _regular(_table(csv))
    t = t[t["setting"] == "default"]
    return span(t["physics_dy_mm"] / t["model_dy_mm"], 2)


def friction_ratio(csv: Path) -> str:
    """The tripod's MuJoCo / model ratio from the lowest to the highest friction, inline."""
    t = _table(csv)
    t = t[(t["gait"] == "tripod") & t["setting"].str.startswith("mu_") | (t["gait"] == "tripod")
          & (t["setting"] == "default")]
    t = t.assign(mu=[float(s.split("_")[1]) if s.startswith("mu_") else 1.0 for s in t["setting"]]).sort_values("mu")
    ratio = t["physics_dy_mm"] / t["model_dy_mm"]
    return (f"{ratio.iloc[0]:.2f}× at μ {t['mu'].iloc[0]:g} to {ratio.iloc[-1]:.2f}× at μ {t['mu'].iloc[-1]:g}")


def regular_text(csv: Path) -> str:
    """What MuJoCo does with the regular gaits, figures from the CSV."""
    from hexlab.docblocks import span

    t = _table(csv)
    base = _regular(t[t["setting"] == "default"])
    tripod = t[t["gait"] == "tripod"].set_index("setting")
    swept = _regular(t)
    stand = t[(t["gait"] == "stand") & (t["setting"] == "default")].iloc[0]
    slip = base["model_foot_slip_mm"] / CYCLES
    travel = base["model_dy_mm"] / CYCLES
    still = abs(stand["physics_dy_mm"]) < 1.0 and abs(stand["physics_dx_mm"]) < 1.0
    ratio = base["physics_dy_mm"] / base["model_dy_mm"]
    straight = base["physics_heading_change_deg"].abs().max() < 5.0
    alike = 0.8 <= (base["physics_foot_slip_mm"] / base["model_foot_slip_mm"]).median() <= 1.25
    return (f"* **Standing: {'it holds' if still else 'it drifts'}.** No foot moves, and MuJoCo "
            f"{'stands still' if still else 'moves'} (dy {stand['physics_dy_mm']:.1f} mm, dx "
            f"{stand['physics_dx_mm']:.1f} mm). "
            f"The body is {stand['model_height_mean_mm'] - stand['physics_height_mean_mm']:.1f} mm lower because the "
            f"servos sag under the weight; that sag is the only height difference.\n"
            f"* **Regular gaits (tripod, ripple, wave): the direction "
            f"{'holds' if straight else 'does not hold'}, the distance {'does not' if ratio.max() < 0.9 else 'roughly'}.** "
            f"At least three feet always support, and the gaits are left/right symmetric. MuJoCo walks them with heading "
            f"drift of at most {base['physics_heading_change_deg'].abs().max():.1f}° and side drift of at most "
            f"{base['physics_dx_mm'].abs().max():.0f} mm in {CYCLES} cycles, at {span(base['physics_dy_mm'] / base['model_dy_mm'], 2)}× "
            f"the predicted distance. The shortfall is not noise. The pelvis servos swing each stance foot along an "
            f"arc about its own axis, and the arcs of the three or more stance feet do not fit one rigid motion of the "
            f"body. The model moves the body by their mean, which leaves its own feet sliding {span(slip, 3)} mm per "
            f"cycle in total against {span(travel, 2)} mm of body travel, so assumption 3 (\"the feet will stay "
            f"approximately static\") cannot hold exactly for these gaits. In MuJoCo the feet slide "
            f"{'about as much' if alike else 'a different amount'} "
            f"({span(base['physics_foot_slip_mm'], 3)} mm against the model's {span(base['model_foot_slip_mm'], 3)} mm "
            f"over {CYCLES} cycles), but against the body's motion, and the distance depends on friction and servo "
            f"compliance: the tripod goes {tripod.loc['mu_0.3', 'physics_dy_mm']:.0f} mm at μ 0.3 and "
            f"{tripod.loc['mu_2.0', 'physics_dy_mm']:.0f} mm at μ 2 against a predicted "
            f"{tripod.loc['default', 'model_dy_mm']:.0f} mm, {tripod.loc['soft', 'physics_dy_mm']:.0f} mm with soft "
            f"servos and {tripod.loc['stiff', 'physics_dy_mm']:.0f} mm with stiff ones. The model's distance was "
            f"{'above' if (swept['physics_dy_mm'] < swept['model_dy_mm']).all() else 'not always above'} MuJoCo's "
            f"for every regular gait in every setting measured (at most {(swept['physics_dy_mm'] / swept['model_dy_mm']).max():.2f}×). "
            f"These are measurements, not an explanation: the sweep does not tell friction from servo compliance "
            f"from the way the model itself moves the feet.")


def evolved_text(csv: Path) -> str:
    """What MuJoCo does with the evolved gaits."""
    from hexlab.docblocks import span

    t = _table(csv)
    ev = t[(t["setting"] == "default") & t["gait"].str.startswith("evolved")]
    ratio = ev["physics_dy_mm"] / ev["model_dy_mm"]
    fell = ev[ev["physics_fell"].astype(bool)]["gait"].str.removeprefix("evolved: ").tolist()
    fails = ((ratio < 0.8) | (ratio > 1.25)).sum()
    return (f"* **Evolved gaits: {'it fails' if fails > len(ev) / 2 else 'it holds for some'}** ({int(fails)} of "
            f"{len(ev)} outside 0.8-1.25x the model's forward distance). GA-evolved gaits exploit the model's rules: the single-slipping-foot "
            f"clause of assumption 3, support triangles that change at every increment, and poses near tipping. "
            f"MuJoCo disagrees in distance (ratios from {ratio.min():.1f} to {ratio.max():.1f}), in direction and in "
            f"heading (MuJoCo turns up to {ev['physics_heading_change_deg'].abs().max():.0f}° in {CYCLES} cycles where "
            f"the model turns at most {ev['model_heading_change_deg'].abs().max():.0f}°). "
            + (f"{len(fell)} of the {len(ev)} fall or drag the body ({', '.join(fell)}). " if fell else "None falls. ")
            + f"Their heights swing by {span(ev['model_height_range_mm'], 2)} mm in {CYCLES} cycles even in the model "
            f"(static poses on changing support triangles), and by {span(ev['physics_height_range_mm'], 2)} mm in "
            f"MuJoCo. An evolved gait should be checked in physics, or evolved with a fitness term that penalises foot "
            f"slip and narrow support, before it goes onto the real robot.")


if __name__ == "__main__":
    from hexlab.fileio import atomic_write_text

    table = compute()
    atomic_write_text(Path(sys.argv[1]) if len(sys.argv) > 1 else CSV, table.to_csv(index=False, float_format="%.6g"))


def options(physics: Path) -> str:
    """The physical parameters hexlab chose (``hexlab.physics.PhysicsOptions``' defaults), in words."""
    from hexlab.physics import PhysicsOptions

    o = PhysicsOptions()
    total = o.body_mass_kg + 6 * (o.coxa_mass_kg + o.femur_mass_kg + o.tibia_mass_kg)
    return (f"The physical parameters are hexlab's choices, in `PhysicsOptions`, because the robot file does not give "
            f"them. The torso is {o.body_mass_kg:g} kg and the links {o.coxa_mass_kg:g}/{o.femur_mass_kg:g}/"
            f"{o.tibia_mass_kg:g} kg (the robot weighs {total:.2g} kg). Servos have kp {o.servo_kp:g} N·m/rad, kv "
            f"{o.servo_kv:g} and a {o.servo_torque_nm:g} N·m torque limit (a digital HS-5645-class servo), with "
            f"{o.armature:g} kg·m² armature. Foot friction μ is {o.friction:g}. `simulate_physics` settles the robot "
            f"in neutral for {o.initial_settle_s:g} s, then applies each increment for `settle_s` ({o.settle_s:g} s) "
            f"in steps of {o.timestep_s * 1000:g} ms.")


def run_time(csv: Path) -> str:
    """How long MuJoCo takes per cycle on the measured gaits (this machine, shared)."""
    from hexlab.docblocks import span
    from hexlab.physics import PhysicsOptions

    o = PhysicsOptions()
    t = _table(csv)
    t = t[(t["setting"] == "default") & (t["increments_per_cycle"] > 0)]
    steps = t["increments_per_cycle"] * o.settle_s / o.timestep_s
    per_step = (t["wall_s_per_cycle"] / steps * 1e6).median()
    ev = t[t["gait"].str.startswith("evolved")]
    regular = _regular(t).set_index("gait")
    return (f"**Run time** (measured with the table below, on this shared machine): about {per_step:.0f} µs per "
            f"physics step; tripod {regular.loc['tripod', 'wall_s_per_cycle']:.2f} s per cycle, wave "
            f"{regular.loc['wave', 'wall_s_per_cycle']:.2f} s, evolved gaits ({span(ev['increments_per_cycle'], 3)} "
            f"increments a cycle) {span(ev['wall_s_per_cycle'], 2)} s per cycle.")


def comparison_setup(csv: Path) -> str:
    """How the comparison was made."""
    return (f"Every gait walks {CYCLES} cycles in the model and, on the same servo increments, in MuJoCo "
            f"(`docs/robot/make.py`, committed as `docs/robot/physics.csv`). The evolved gaits are the best of the "
            f"committed study's runs with seed {SEED} (`docs/study/records/<strategy>-seed{SEED:03d}/best_gait.json`, "
            f"the same gaits as `hexlab evolve --strategy S --generations 700 --seed {SEED}`). The **slip** column "
            f"totals how far supporting feet slid over the {CYCLES} cycles, summed over the feet. For the model it is "
            f"the residual its rule leaves: the body moves by the *mean* of the supporting feet's displacements, so "
            f"feet whose arcs disagree must slide. For MuJoCo it is the measured sliding. dy is forward, dx is to the "
            f"right, dψ is the heading change (left +), and h is the mean height (range in brackets); every length is "
            f"in mm and covers the {CYCLES} cycles.")


def sizes(golden: Path) -> str:
    """The SSC-32 export's sizes, from the golden files the tests compare it with."""
    per_position = (golden / "tripod_ssc32.txt").read_bytes()
    per_increment = (golden / "tripod_ssc32_increments.txt").read_bytes()
    end = bytes([13, 10])  # each command ends in CR LF
    move = len(per_position.split(end)[1]) + len(end)
    baud = 115200
    return (f"**Sizes (default robot, one cycle).** Tripod: {per_position.count(end)} commands, "
            f"{len(per_position):,} bytes (the golden file `tests/golden/tripod_ssc32.txt`). Tripod per increment: "
            f"{per_increment.count(end)} commands, {len(per_increment):,} bytes (`tripod_ssc32_increments.txt`). A "
            f"group move is {move} bytes: at {baud} baud (ten bits a byte) it takes about "
            f"{move * 10 / baud * 1000:.0f} ms to transmit, well under one move's time.")
