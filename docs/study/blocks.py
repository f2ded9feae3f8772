"""The generated blocks of docs/study.md: every figure the page quotes, from the committed study.

Each function takes the committed paths its block names (hexlab.docblocks) and returns the
block's Markdown; ``python -m hexlab.docblocks docs/study.md`` re-renders them. The study is
docs/study (``study.json``, ``runs.parquet``, ``generations.parquet``, ``records/``), the
defaults arm of the readings study (docs/readings.md).
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

from hexlab.docblocks import figure as _n
from hexlab.docblocks import span as _range

PAPER_BEST, PAPER_GENERATIONS = 61.06, 684


@lru_cache(maxsize=None)
def _tables(study: Path):
    from hexlab.study import read_study

    return read_study(study)


@lru_cache(maxsize=None)
def _arm(study: Path):
    """The study's runs as the readings study reads them (:func:`hexlab.sensitivity.arm_runs`)."""
    from hexlab import sensitivity as S

    return S.arm_runs(study, "defaults")


def magnitudes(report: Path) -> str:
    """The A12 effect-size bands of hexlab.report, inline."""
    from hexlab.report import A12_MAGNITUDES

    names = "/".join(name for name, _ in A12_MAGNITUDES) + "/large"
    return f"{names} at {'/'.join(f'{d:g}' for _, d in A12_MAGNITUDES)} from 0.5"


def wilcoxon_floor(study: Path) -> str:
    """The smallest two-sided Wilcoxon p the study's seeds allow, as a sentence."""
    seeds = len(json.loads((study / "study.json").read_text(encoding="utf-8"))["seeds"])
    return (f"With {seeds} seeds the smallest possible two-sided Wilcoxon p is 2/{2 ** seeds:,} = "
            f"{2 / 2 ** seeds:.3g}.")


def cost(study: Path) -> str:
    """What the committed study cost: runs, evaluations, the sweep's wall time, the runs' GA time."""
    runs, _ = _tables(study)
    doc = json.loads((study / "study.json").read_text(encoding="utf-8"))
    config = doc["config"]
    wall = sum(s["wall_time_s"] for s in doc["sessions"])
    ga = runs["elapsed_s"].sum()
    per = runs["evaluations"].sum() / ga
    by = runs.groupby("strategy", sort=False)["elapsed_s"].mean()
    return (f"Default (paper) GA: population {config['population_size']}, {config['mutants']} mutants x "
            f"{config['genes_per_mutant']} genes, crossover rate {config['crossover_rate']:g}, "
            f"{config['generations']} generations, checkpoint every {doc['checkpoint_every']}. {len(runs)} runs, "
            f"{runs['evaluations'].sum():,} gait evaluations.\n\n"
            f"**Wall time: {wall:,.0f} s ({wall / 60:.1f} min)** in {len(doc['sessions'])} sweep session(s) with two "
            f"worker processes on this two-core machine, which other engineers' test runs were loading at the same "
            f"time. The GA time summed over the runs is {ga:,.0f} s ({per:,.0f} evaluations/s per single-threaded "
            f"worker under that load); mean run time by strategy: "
            + ", ".join(f"{s} {t:.0f} s" for s, t in by.items()) + ".")


def files(study: Path) -> str:
    """The committed files of the study and their sizes."""
    _, generations = _tables(study)

    def size(path: Path) -> str:
        total = sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) if path.is_dir() else path.stat().st_size
        return f"{total / 1e6:.1f} MB" if total >= 1e6 else f"{total / 1e3:.0f} kB"

    records = study / "records"
    return (f"Committed in docs/study/: `study.json`, `runs.parquet` ({size(study / 'runs.parquet')}), "
            f"`generations.parquet` ({size(study / 'generations.parquet')}, {len(generations):,} rows), "
            f"`records/<run_id>/manifest.json` and `best_gait.json` for every run ({size(records)}), "
            f"`report.html` and `summary.md`.")


def summary(study: Path) -> str:
    """The study's summary table: hexlab.report.summary_markdown of the committed tables."""
    from hexlab.report import generations_to_target, summary_markdown, target_summary

    runs, generations = _tables(study)
    hits = generations_to_target(generations, PAPER_BEST)
    return summary_markdown({"runs": runs, "target": PAPER_BEST, "target_summary": target_summary(hits)}).strip()


@lru_cache(maxsize=None)
def _presets(gaits: Path):
    from hexlab.report import PRESETS, preset_table

    return preset_table(presets=tuple(p for p in PRESETS if (gaits / f"{p}.csv").is_file()))


def presets(gaits: Path) -> str:
    """How the hand-made presets score: fast, straight, and far past the 1 m target."""
    t = _presets(gaits)
    names = ", ".join(g.removeprefix("preset: ") for g in t["gait"])
    return (f"The presets ({names}) walk {_range(t['rho_mm'], 2)} mm per cycle straight ahead "
            f"(at most {t['heading_change_deg'].abs().max():.1g} deg/cycle of turn), {_range(t['steps'], 2)} steps "
            f"and {t['height_std_mm'].abs().max():.2g} mm height deviation: they score "
            f"{_range(t['distance'], 3)} under `distance` but {_range(t['target'], 3)} under `target`/`bounded` and "
            f"{_range(t['paper'], 3)} under `paper`, because 100 cycles take them {_range(t['end_y_mm'] / 1000, 2)} m, "
            f"{_range((t['end_y_mm'] - 1000) / 1000, 2)} m past a 1 m target.")


def _compare(study: Path, metric: str, a: str, b: str):
    from hexlab.report import compare_conditions

    runs, _ = _tables(study)
    table = compare_conditions(runs, metric)
    row = table[(table["a"] == a) & (table["b"] == b)]
    return row.iloc[0]


def section4(study: Path, arms: Path) -> str:
    """docs/study.md's table: what the paper says in §4, what the defaults arm measures, the verdict."""
    from hexlab import sensitivity as S
    from hexlab import verdicts as V

    runs, _ = _tables(study)
    arm = _arm(study)
    lift = S.tripod_mm_per_lift()
    verdicts = V.claim_verdicts(arm, lift).set_index("claim")
    standing = V.standing(V.robustness(arm, lift))
    shares = V.direction_shares(arm).set_index("strategy")
    by = {s: g for s, g in runs.groupby("strategy", sort=False)}
    d, t, b, p = (by[s] for s in ("distance", "target", "bounded", "paper"))

    def turn(g):
        return g["heading_change_deg"].abs()

    cells = {}
    dirs = shares.loc["distance"]
    cells["diagonal"] = (f"heading change at most {_n(turn(d).max(), 1)} deg/cycle in {len(d)}/{len(d)} runs; "
                         f"direction of travel {_range(d['direction_deg'].abs(), 3)} deg off straight ahead: "
                         + ", ".join(f"{k} {dirs[k]}" for k in V.DIRECTIONS))
    radius = (t["rho_mm"] / np.radians(turn(t))).median() / 1000
    cells["arcs"] = (f"{_n(turn(t).median())} deg/cycle of turning at {_n(t['rho_mm'].median())} mm/cycle: circles "
                     f"of ~{_n(radius, 2)} m radius, {_n(turn(t).median() * 100 / 360, 2)} turns in 100 cycles, "
                     f"ending {_n(t['distance_to_target_mm'].median(), 2)} mm from the target (median fitness "
                     f"{_n(t['best_fitness'].median())})")
    bt = _compare(study, "abs_heading_change_deg", "target", "bounded")
    cells["straighter but inefficient"] = (
        f"heading change {_n(turn(b).median())} deg/cycle ({_n(turn(t).median() / turn(b).median(), 2)}x less than "
        f"target's, A12 = {bt['a12']:.2f}, Wilcoxon p = {bt['wilcoxon_p']:.2g}); {_n(b['rho_mm'].median())} mm per "
        f"cycle with {_n(b['steps'].median())} steps per cycle")
    pb = _compare(study, "abs_heading_change_deg", "bounded", "paper")
    left = arm[arm["strategy"] == "paper"]["corridor_cycle"]
    reached = arm[arm["strategy"] == "paper"]["gen_to_paper_best"].dropna()
    cells["approximately straight, inefficient, 61 %"] = (
        f"ends {_n(p['end_y_mm'].median())} mm forward and {_n(p['lateral_drift_mm'].abs().median())} mm sideways "
        f"(medians after 100 cycles), {_n(p['steps'].median())} steps (bounded: {_n(b['steps'].median())}), an arc of "
        f"{_n(turn(p).median())} deg/cycle against bounded's {_n(turn(b).median())} (A12 = {pb['a12']:.2f}, "
        f"Wilcoxon p = {pb['wilcoxon_p']:.2g}); {int((left > 0).sum())}/{len(left)} runs scored where they leave the "
        f"corridor; 61.06 % reached by {len(reached)}/{len(left)} runs, median generation {_n(reached.median())}; "
        f"final {_n(p['best_fitness'].median())} %")
    lines = ["| §4 claim (strategy) | the paper | hexlab (median over 10 seeds unless said) | verdict | "
             "how firm (the rule moved x0.5, x1.5, or read as the paper's words) |", "|---|---|---|---|---|"]
    for c in V.CLAIMS.values():
        v = verdicts.loc[c.name]
        lines.append(f"| {c.name} ({c.strategy}) | {c.paper} | {cells[c.name]} | **{v['verdict']}** "
                     f"({v['meet']}/{v['runs']}) | {standing[('defaults', c.name)]} |")
    final = V.CLAIMS["approximately straight, inefficient, 61 %"].thresholds["max_turn"]
    arcs = int((turn(p) >= final).sum())
    if arcs > len(p) / 2:
        lines += ["", f"{arcs} of {len(p)} `paper` gaits turn {final:g} deg/cycle or more: they are \"approximately "
                  f"straight\" only as a chord, and the paper's own conclusion (other runs \"formed larger arcs\") "
                  f"matches hexlab better than its Figure 7."]
    return "\n".join(lines)


@lru_cache(maxsize=None)
def _random_gaits(count: int = 5000, seed: int = 1):
    """The cycle summaries of ``count`` random tables (hexlab.randomsearch.draw, ``default_rng(seed)``)."""
    from hexlab.motion import evaluate_gaits
    from hexlab.randomsearch import draw
    from hexlab.robot import default_robot

    return evaluate_gaits(default_robot(), draw(np.random.default_rng(seed), count))


def _bow_m(runs) -> np.ndarray:
    """How far each best gait's 100-cycle eq. 16 path strays sideways from its chord, m."""
    from hexlab.motion import evaluate_gaits
    from hexlab.robot import default_robot
    from hexlab.summary import extrapolate_path

    states = np.stack([np.asarray(json.loads(x), dtype=np.int64) for x in runs["best_states"]])
    path = extrapolate_path(evaluate_gaits(default_robot(), states), 100)
    end = path[:, -1:, :]
    cross = np.abs(path[..., 0] * end[..., 1] - path[..., 1] * end[..., 0]) / np.hypot(end[..., 0], end[..., 1])
    return cross.max(axis=1) / 1000


def why(study: Path, gaits: Path, robot: Path) -> str:
    """docs/study.md's "Why" bullets, each figure from the study, the presets or random tables."""
    from hexlab import sensitivity as S
    from hexlab.fitness import get_strategy
    from hexlab.gait import load_preset
    from hexlab.motion import evaluate_gaits
    from hexlab.robot import default_robot

    runs, _ = _tables(study)
    arm = _arm(study)
    by = {s: g for s, g in runs.groupby("strategy", sort=False)}
    d, b, p = by["distance"], by["bounded"], by["paper"]
    t = _presets(gaits)
    tripod = evaluate_gaits(default_robot(), load_preset("tripod").states)
    at_10m = float(get_strategy("paper")(tripod, target_mm=10000.0).total[0])
    evolved_best = float(p["best_fitness"].max())
    rnd = _random_gaits()
    turn = np.abs(rnd.heading_change_deg)
    chord = (100 - 1) / 2
    slope, corr_b = np.polyfit(b["heading_change_deg"], b["direction_deg"], 1)[0], \
        np.corrcoef(b["heading_change_deg"], b["direction_deg"])[0, 1]
    corr_p = np.corrcoef(p["heading_change_deg"], p["direction_deg"])[0, 1]
    straight = int((d["heading_change_deg"].abs() < 0.001).sum())
    paper = arm[arm["strategy"] == "paper"]
    left = paper[paper["corridor_cycle"] > 0]
    stops = []
    if len(left):
        states = np.stack([np.asarray(json.loads(x), dtype=np.int64) for x in left["best_states"]])
        scored = get_strategy("paper")(evaluate_gaits(default_robot(), states)).components
        for j, (_, r) in enumerate(left.iterrows()):
            stops.append(f"seed {r['seed']} ({_n(r['rho_mm'], 2)} mm/cycle, {_n(r['steps'])} steps) leaves at "
                         f"x = {scored['x_mm'][j]:.0f} mm, y = {scored['y_mm'][j]:.0f} mm in cycle "
                         f"{int(r['corridor_cycle'])} (Target F {scored['target_f'][j]:.0f})")
    reached = paper["gen_to_paper_best"].dropna()
    creep = [g["rho_mm"].median() for g in (b, p)]
    near = all(5 <= c <= 20 for c in creep)
    on_chord = abs(corr_b) >= 0.9
    out_b = int((arm[arm["strategy"] == "bounded"]["corridor_cycle"] > 0).sum())
    early = reached.median() < PAPER_GENERATIONS / 2 if len(reached) else False
    bullets = [
        f"* **The 1 m / 100-cycle target rewards ~{1000 / 100:g} mm per cycle.** Every strategy from `target` on "
        f"scores the eq. 16 position after (at most) 100 cycles against (0, 1000) mm, so the ideal gait nets "
        f"{1000 / 100:g} mm per cycle. bounded and paper gaits {'do nearly that' if near else 'do not'} "
        f"({_n(creep[0])} and {_n(creep[1])} mm/cycle, medians), while the hand-made presets walk "
        f"{_range(t['rho_mm'], 2)} mm. {_n(b['steps'].median())} leg lifts a cycle for {_n(creep[0], 2)} mm of "
        f"progress (bounded) is the \"very inefficient\" gait of §4; it is what the fitness asks for, not a failure of "
        f"the GA. (Section 4 writes \"1000 cm\" where §3 writes one metre and eq. 17 uses (0, 1000): with a 10 m target "
        f"the tripod preset would score {at_10m:.0f} % under `paper`, "
        f"{'above' if at_10m > evolved_best else 'below'} the best evolved `paper` gait here "
        f"({evolved_best:.1f} %); docs/readings.md runs that reading.)",
        f"* **The fitness sees only the endpoint, and the model makes turning cheap and straightness rare.** Among "
        f"{len(rnd):,} random tables (`hexlab.randomsearch.draw`, seed 1) the median heading change is "
        f"{_n(np.median(turn), 2)} deg/cycle and only {np.mean(turn < 0.01):.2%} turn less than 0.01 deg/cycle; the "
        f"median speed is {_n(np.median(rnd.rho_mm), 2)} mm/cycle. A constant-turn gait walks a circular arc (eq. 16), "
        f"and the endpoint after 100 cycles lies on the chord direction `theta1 + {chord:g} theta2`. The evolved "
        f"bounded gaits {'sit near that line' if on_chord else 'do not all sit on that line'}: the best linear fit "
        f"is direction of travel = {slope:.1f} x heading change, with correlation {abs(corr_b):.3f} (paper: "
        f"{abs(corr_p):.2f}); their 100-cycle paths stray {_range(_bow_m(b), 2)} m sideways from their chords, and "
        f"{out_b} of {len(b)} leave the corridor. Straight and arced paths to the same endpoint score the same, and "
        f"arcs are far more plentiful in the model's gait space.",
        f"* **{'The GA can find straight gaits when asked' if straight == len(d) else 'Straight gaits when asked'}.** "
        f"Under `distance`, whose heading penalty is the only term that rewards straightness, {straight}/{len(d)} "
        f"runs reach a heading change below 0.001 deg/cycle."
        + (" So the arcs of target, bounded and paper come from what those fitnesses measure together with the "
           "model's gait space, not from the GA's search power." if straight == len(d) else ""),
        f"* **The corridor check is a stop rule, not a penalty** (the `corridor` reading, docs/readings.md). "
        f"bounded and paper score the position where the path first leaves the corridor. The `paper` runs whose best "
        f"gait leaves it: " + ("; ".join(stops) + " — each scored there, though it would walk on."
                              if stops else "none."),
        f"* **{'Why 61.06 % comes so early' if early else 'When 61.06 % comes'}.** The GA passes 61.06 % under "
        f"`paper` after {_range(reached, 3)} generations (median {_n(reached.median())}, in {len(reached)} of "
        f"{len(paper)} runs); the paper needed 684. Evolved `paper` gaits reach {_range(p['best_fitness'], 2)} % here. "
        f"The random-search control (below, and docs/readings.md) puts these figures beside the best of as many random "
        f"tables. Possible causes: the paper's model (e.g. its step count alpha or height deviation, which dominate "
        f"the secondary 25 %), its random initialisation, or its 39-hour MATLAB runs being fewer and shorter than "
        f"reported; hexlab cannot tell which.",
    ]
    return "\n".join(bullets)
