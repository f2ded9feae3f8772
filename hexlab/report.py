"""A study's HTML report: statistics across seeds and strategies, and plotly figures.

The report is one self-contained HTML file: plotly.js is embedded once, inline,
so it opens offline (no CDN, no other file). It is built from the study's tables
(``runs.parquet``, ``generations.parquet``, see :mod:`hexlab.study`) alone.

A *condition* is a strategy with its grid-axis values (the run id without its seed);
conditions are compared run for run on the same seeds.

Statistics (scipy):

* **Generations to a target** (default the paper's 61.06 %): the first generation
  whose best fitness reaches it. Runs that never do are *censored* at their
  budget: the report gives the fraction that reached it, the median among those,
  and the empirical share reached by each generation (with all runs censored at the
  same budget this is the Kaplan-Meier estimate).
* **Paired comparisons**: for each pair of conditions and each metric, the
  Wilcoxon signed-rank test over the seeds both have, the Mann-Whitney U test
  (unpaired), and the Vargha-Delaney effect size
  ``A12 = P(X > Y) + 0.5 P(X = Y)`` (0.5: no difference; > 0.5: the first
  condition is larger; 0.56 / 0.64 / 0.71 are the usual small / medium / large bounds).
"""

from __future__ import annotations

import html
import json
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.fileio import atomic_write_text

__all__ = [
    "vargha_delaney_a12",
    "conditions",
    "generations_to_target",
    "target_summary",
    "compare_conditions",
    "behaviour_table",
    "cross_score_table",
    "preset_table",
    "build_report",
    "write_report",
    "summary_markdown",
    "PAPER_BEST_FITNESS",
]

#: The paper's best evolved gait's fitness (section 4), percent.
PAPER_BEST_FITNESS = 61.06
PRESETS = ("tripod", "ripple", "wave")
#: Metrics compared pair by pair: column -> description.
COMPARED = {
    "best_fitness": "final best fitness under the run's own strategy (scales differ between strategies)",
    "score_paper": "the best gait's fitness under the paper's final strategy (a common yardstick)",
    "abs_direction_deg": "|direction of travel from straight ahead| (deg)",
    "abs_heading_change_deg": "|heading change per cycle| (deg)",
    "abs_lateral_drift_mm": "|sideways drift after 100 cycles| (mm)",
}
BEHAVIOUR = {
    "direction_deg": "direction of travel (deg, left +)",
    "abs_direction_deg": "|direction of travel| (deg)",
    "heading_change_deg": "heading change per cycle (deg, left +)",
    "abs_heading_change_deg": "|heading change| per cycle (deg)",
    "curvature_per_m": "path curvature (1/m)",
    "rho_mm": "distance per cycle (mm)",
    "steps": "steps per cycle",
    "height_std_mm": "height std (mm)",
    "slide_mm": "stance-foot slide per cycle (mm)",
    "lateral_drift_mm": "lateral drift at 100 cycles (mm, right +)",
    "end_y_mm": "forward at 100 cycles (mm)",
    "distance_to_target_mm": "distance to the 1 m target at 100 cycles (mm)",
}


# ------------------------------------------------------------------ statistics


def vargha_delaney_a12(x: Sequence[float], y: Sequence[float]) -> float:
    """``P(X > Y) + 0.5 P(X = Y)`` over all pairs of a value of ``x`` ``(n,)`` and one of ``y`` ``(m,)``.

    >>> vargha_delaney_a12([3, 4], [1, 3])
    0.875
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    if x.size == 0 or y.size == 0:
        raise InvalidInputError(f"A12 needs two non-empty samples, got sizes {x.size} and {y.size}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise InvalidInputError("A12 needs finite values")
    greater = (x[:, None] > y[None, :]).sum()
    equal = (x[:, None] == y[None, :]).sum()
    return float((greater + 0.5 * equal) / (x.size * y.size))


#: Vargha-Delaney magnitudes: a name while ``|A12 - 0.5|`` is below its bound, ``large`` beyond the last.
A12_MAGNITUDES: tuple[tuple[str, float], ...] = (("negligible", 0.06), ("small", 0.14), ("medium", 0.21))


def _magnitude(a12: float) -> str:
    d = abs(a12 - 0.5)
    return next((name for name, bound in A12_MAGNITUDES if d < bound), "large")


def conditions(runs) -> list[str]:
    """Condition labels in the order they first appear in ``runs``."""
    return list(dict.fromkeys(_condition(runs)))


def _condition(frame):
    return frame["run_id"].str.replace(r"-seed\d+$", "", regex=True)


def generations_to_target(generations, target: float = PAPER_BEST_FITNESS):
    """Per run: ``run_id, condition, seed, reached, generation, budget``.

    ``generation`` is the first generation whose best fitness is ``>= target``;
    NaN (censored) for runs that never reach it within their ``budget`` (last generation).
    """
    import pandas as pd

    rows = []
    for run_id, g in generations.groupby("run_id", sort=False):
        hit = g.loc[g["best"] >= target, "generation"]
        rows.append({"run_id": run_id, "seed": int(g["seed"].iloc[0]), "reached": not hit.empty,
                     "generation": float(hit.iloc[0]) if not hit.empty else np.nan,
                     "budget": int(g["generation"].max())})
    out = pd.DataFrame(rows, columns=["run_id", "seed", "reached", "generation", "budget"])
    out.insert(1, "condition", _condition(out) if len(out) else [])
    return out


def target_summary(hits):
    """Per condition: runs, reached, fraction reached, median / min generation among those that did."""
    import pandas as pd

    rows = []
    for cond, g in hits.groupby("condition", sort=False):
        reached = g.loc[g["reached"], "generation"]
        rows.append({"condition": cond, "runs": len(g), "reached": int(g["reached"].sum()),
                     "fraction": float(g["reached"].mean()),
                     "median_generation_if_reached": float(reached.median()) if len(reached) else np.nan,
                     "first_generation": float(reached.min()) if len(reached) else np.nan,
                     "budget": int(g["budget"].max())})
    return pd.DataFrame(rows)


def _with_abs(runs):
    runs = runs.copy()
    for col in ("direction_deg", "heading_change_deg", "lateral_drift_mm"):
        if col in runs:
            runs[f"abs_{col}"] = runs[col].abs()
    runs["condition"] = _condition(runs)
    return runs


def compare_conditions(runs, metric: str, order: Sequence[str] | None = None):
    """Every pair of conditions on ``metric``: Wilcoxon (paired on seed), Mann-Whitney U, A12.

    Returns a DataFrame: ``a, b, n_a, n_b, n_pairs, median_a, median_b, wilcoxon_p,
    mannwhitney_u, mannwhitney_p, a12, effect``. A Wilcoxon p is NaN when fewer than
    two seeds are shared or every paired difference is zero.
    """
    import pandas as pd
    from scipy import stats

    runs = _with_abs(runs)
    if metric not in runs:
        raise InvalidInputError(f"metric {metric!r} is not a column of the runs table")
    order = list(order or conditions(runs))
    rows = []
    for i, a in enumerate(order):
        for b in order[i + 1:]:
            xa = runs.loc[runs["condition"] == a, ["seed", metric]].dropna()
            xb = runs.loc[runs["condition"] == b, ["seed", metric]].dropna()
            if xa.empty or xb.empty:
                continue
            paired = xa.merge(xb, on="seed", suffixes=("_a", "_b"))
            diff = paired[f"{metric}_a"] - paired[f"{metric}_b"]
            w_p = np.nan
            if len(paired) >= 2 and np.any(diff != 0):
                w_p = float(stats.wilcoxon(paired[f"{metric}_a"], paired[f"{metric}_b"]).pvalue)
            u = stats.mannwhitneyu(xa[metric], xb[metric], alternative="two-sided")
            a12 = vargha_delaney_a12(xa[metric], xb[metric])
            rows.append({"a": a, "b": b, "n_a": len(xa), "n_b": len(xb), "n_pairs": len(paired),
                         "median_a": float(xa[metric].median()), "median_b": float(xb[metric].median()),
                         "wilcoxon_p": w_p, "mannwhitney_u": float(u.statistic), "mannwhitney_p": float(u.pvalue),
                         "a12": a12, "effect": _magnitude(a12)})
    return pd.DataFrame(rows)


def _median_iqr(values) -> str:
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return "-"
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return f"{_num(med)} [{_num(q1)}, {_num(q3)}]"


def _num(v: float) -> str:
    """3 significant digits, whole numbers from 1000 on, and 0 below 5e-4 (no exponents)."""
    if abs(v) < 5e-4:
        return "0"
    if abs(v) >= 1000:
        return f"{v:.0f}"
    return f"{v:.3g}" if abs(v) >= 0.01 else f"{v:.4f}"


def behaviour_table(runs):
    """Per condition, median [IQR] over seeds of each behaviour metric of the best gaits."""
    import pandas as pd

    runs = _with_abs(runs)
    rows = []
    for cond, g in runs.groupby("condition", sort=False):
        row = {"condition": cond, "runs": len(g)}
        row.update({label: _median_iqr(g[col]) for col, label in BEHAVIOUR.items() if col in g})
        rows.append(row)
    return pd.DataFrame(rows)


def cross_score_table(runs, strategies: Sequence[str] | None = None):
    """Median score of each condition's best gaits under every strategy (``score_<name>`` columns)."""
    import pandas as pd

    runs = _with_abs(runs)
    cols = [c for c in runs.columns if c.startswith("score_")]
    if strategies is not None:
        cols = [f"score_{s}" for s in strategies if f"score_{s}" in runs]
    rows = []
    for cond, g in runs.groupby("condition", sort=False):
        rows.append({"gait": f"evolved: {cond} (median of {len(g)})",
                     **{c.removeprefix("score_"): float(g[c].median()) for c in cols}})
    return pd.DataFrame(rows)


def preset_table(robot=None, presets: Sequence[str] = PRESETS):
    """The preset gaits scored under every registered strategy, with their behaviour metrics."""
    import pandas as pd

    from hexlab.fitness import get_strategy, strategy_names
    from hexlab.gait import load_preset
    from hexlab.motion import evaluate_gaits
    from hexlab.robot import default_robot
    from hexlab.study import behaviour_metrics

    robot = robot or default_robot()
    states = np.stack([load_preset(p).states for p in presets])
    summary = evaluate_gaits(robot, states)
    metrics = behaviour_metrics(summary)
    scores = {name: get_strategy(name)(summary).total for name in strategy_names()}
    rows = []
    for i, name in enumerate(presets):
        rows.append({"gait": f"preset: {name}", **{s: float(v[i]) for s, v in scores.items()},
                     **{k: float(metrics[k][i]) for k in ("rho_mm", "direction_deg", "heading_change_deg", "steps",
                                                           "height_std_mm", "slide_mm", "end_y_mm")}})
    return pd.DataFrame(rows)


# ------------------------------------------------------------------ figures


def _colour(k: int) -> str:
    from plotly.colors import qualitative

    return qualitative.Plotly[k % len(qualitative.Plotly)]


def _rgba(hex_colour: str, alpha: float) -> str:
    h = hex_colour.lstrip("#")
    r, g, b = (int(h[i:i + 2], 16) for i in (0, 2, 4))
    return f"rgba({r},{g},{b},{alpha})"


def _grid(n: int) -> tuple[int, int]:
    cols = 1 if n == 1 else 2
    return (n + cols - 1) // cols, cols


def fitness_bands_figure(generations, order: Sequence[str], target: float | None = PAPER_BEST_FITNESS):
    """Best fitness over generations per condition: median across seeds, IQR band and min-max band."""
    from plotly.subplots import make_subplots
    import plotly.graph_objects as go

    generations = generations.assign(condition=_condition(generations))
    rows, cols = _grid(len(order))
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=list(order), shared_xaxes=True)
    for k, cond in enumerate(order):
        table = generations[generations["condition"] == cond].pivot(index="generation", columns="seed", values="best")
        gen = table.index.to_numpy()
        q = np.nanpercentile(table.to_numpy(), [0, 25, 50, 75, 100], axis=1)
        colour, r, c = _colour(k), k // cols + 1, k % cols + 1
        for lo, hi, alpha, label in ((q[0], q[4], 0.12, "min-max"), (q[1], q[3], 0.3, "IQR")):
            fig.add_trace(go.Scatter(x=np.r_[gen, gen[::-1]], y=np.r_[hi, lo[::-1]], fill="toself",
                                     fillcolor=_rgba(colour, alpha), line=dict(width=0), hoverinfo="skip",
                                     name=f"{cond} {label}", showlegend=False), row=r, col=c)
        fig.add_trace(go.Scatter(x=gen, y=q[2], name=f"{cond} median", line=dict(color=colour)), row=r, col=c)
        if target is not None:
            fig.add_hline(y=target, line_dash="dot", line_color="grey", row=r, col=c)
    fig.update_xaxes(title_text="generation", row=rows)
    fig.update_yaxes(title_text="best fitness (%)", col=1)
    fig.update_layout(height=330 * rows, title="Best fitness across seeds: median, IQR and min-max bands"
                      + (f" (dotted: {target:g} %)" if target is not None else ""), showlegend=False)
    return fig


def target_figure(hits, order: Sequence[str], target: float):
    """Share of runs whose best fitness has reached ``target`` by each generation (censored runs never count)."""
    import plotly.graph_objects as go

    fig = go.Figure()
    for k, cond in enumerate(order):
        g = hits[hits["condition"] == cond]
        if g.empty:
            continue
        budget = int(g["budget"].max())
        gens = np.arange(budget + 1)
        reached = g["generation"].to_numpy()
        share = [(np.nan_to_num(reached, nan=np.inf) <= x).mean() for x in gens]
        fig.add_trace(go.Scatter(x=gens, y=share, name=cond, line=dict(color=_colour(k), shape="hv")))
    fig.update_layout(title=f"Share of runs that reached {target:g} % by each generation", height=380,
                      xaxis_title="generation", yaxis_title="share of runs", yaxis_range=[-0.02, 1.02])
    return fig


def distribution_figure(runs, order: Sequence[str]):
    """Final best fitness (own strategy) and the best gaits' paper score, one box with points per condition."""
    from plotly.subplots import make_subplots
    import plotly.graph_objects as go

    runs = _with_abs(runs)
    fig = make_subplots(rows=1, cols=2, subplot_titles=["final best fitness (own strategy)",
                                                        "best gait under the paper's strategy"])
    for k, cond in enumerate(order):
        g = runs[runs["condition"] == cond]
        for col, c in (("best_fitness", 1), ("score_paper", 2)):
            if col in g:
                fig.add_trace(go.Box(y=g[col], name=cond, boxpoints="all", jitter=0.4, marker_color=_colour(k),
                                     text=g["run_id"], showlegend=False), row=1, col=c)
    fig.update_yaxes(title_text="fitness (%)", col=1)
    fig.update_layout(height=420, title="Final fitness distributions across seeds")
    return fig


def paths_figure(runs, order: Sequence[str], robot=None, cycles: int = 100, boundary_mm: float = 300.0):
    """Eq. 16 paths of every run's best gait over ``cycles`` cycles, one panel per condition."""
    from plotly.subplots import make_subplots
    import plotly.graph_objects as go

    from hexlab.motion import evaluate_gaits
    from hexlab.robot import default_robot
    from hexlab.summary import extrapolate_path

    robot = robot or default_robot()
    rows, cols = _grid(len(order))
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=list(order))
    for k, cond in enumerate(order):
        g = runs[_condition(runs) == cond]
        states = np.stack([np.asarray(json.loads(s), dtype=np.int8) for s in g["best_states"]])
        paths = extrapolate_path(evaluate_gaits(robot, states), cycles)
        r, c = k // cols + 1, k % cols + 1
        for j, (run_id, xy) in enumerate(zip(g["run_id"], paths)):
            xy = np.vstack([[0.0, 0.0], xy])
            fig.add_trace(go.Scatter(x=xy[:, 0], y=xy[:, 1], mode="lines", name=run_id, showlegend=False,
                                     line=dict(color=_colour(j), width=1.5)), row=r, col=c)
        fig.add_trace(go.Scatter(x=[0], y=[1000], mode="markers", marker=dict(symbol="star", size=12, color="black"),
                                 name="target", showlegend=False), row=r, col=c)
        for sign in (-1, 1):
            fig.add_vline(x=sign * boundary_mm, line_dash="dash", line_color="firebrick", row=r, col=c)
        axis = "" if k == 0 else str(k + 1)
        fig.update_yaxes(scaleanchor=f"x{axis}", scaleratio=1, row=r, col=c)
    fig.update_xaxes(title_text="x (mm, right)")
    fig.update_yaxes(title_text="y (mm, ahead)", col=1)
    fig.update_layout(height=480 * rows, title=f"Paths of the best gaits over {cycles} cycles (eq. 16); "
                      f"star: the 1 m target, dashed: +-{boundary_mm:g} mm boundaries")
    return fig


# ------------------------------------------------------------------ the page


def build_report(study_dir: str | os.PathLike, target: float = PAPER_BEST_FITNESS) -> dict[str, Any]:
    """Tables and figures of a study (the content of :func:`write_report`), as a dict."""
    from hexlab.study import verify_study

    study_dir = Path(study_dir)
    if not np.isfinite(target):
        raise InvalidInputError(f"target must be a finite number, got {target!r}")
    # study.json checked against the registries, the tables against the run records (its plugins are data)
    spec, doc, runs, generations, trimmed = verify_study(study_dir)
    if runs.empty:
        raise InvalidInputError(f"study {study_dir} has no runs yet (run `hexlab sweep` first)")
    order = conditions(runs)
    hits = generations_to_target(generations, target)
    return {
        "spec": spec,
        "trimmed": trimmed,
        "sessions": doc.get("sessions", []),
        "runs": runs,
        "order": order,
        "target": target,
        "target_runs": hits,
        "target_summary": target_summary(hits),
        "comparisons": {m: compare_conditions(runs, m, order) for m in COMPARED if m in _with_abs(runs)},
        "behaviour": behaviour_table(runs),
        "scores": cross_score_table(runs, spec.strategies),
        "presets": preset_table(),
        "figures": {
            "fitness": fitness_bands_figure(generations, order, target),
            "target": target_figure(hits, order, target),
            "distributions": distribution_figure(runs, order),
            "paths": paths_figure(runs, order),
        },
    }


_CSS = """
body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.6em 0 1.4em;font-size:0.88em}
th,td{border:1px solid #ccc;padding:3px 7px;text-align:right} th{background:#f3f3f3}
td:first-child,th:first-child{text-align:left} .note{color:#555;font-size:0.9em}
"""


def _table(frame, digits: int = 4) -> str:
    def fmt(v):
        if isinstance(v, (float, np.floating)):
            if not np.isfinite(v):
                return "-"
            return f"{v:.{digits}g}"
        return html.escape(str(v))

    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    body = "".join("<tr>" + "".join(f"<td>{fmt(v)}</td>" for v in row) + "</tr>" for row in frame.itertuples(index=False))
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def render_html(content: Mapping[str, Any], title: str) -> str:
    """The report page: plotly.js inline once, then sections of tables and figures."""
    from plotly.offline import get_plotlyjs

    spec = content["spec"]
    runs = content["runs"]
    wall = sum(s.get("wall_time_s", 0.0) for s in content["sessions"])
    cpu = float(runs["elapsed_s"].sum()) if "elapsed_s" in runs else float("nan")
    status = ", ".join(f"{n} {s}" for s, n in runs["status"].value_counts().items())
    fig = {k: f.to_html(full_html=False, include_plotlyjs=False, include_mathjax=False, div_id=f"fig-{k}")
           for k, f in content["figures"].items()}
    e = html.escape
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        f"<title>{e(title)}</title><style>{_CSS}</style>",
        f"<script type='text/javascript'>{get_plotlyjs()}</script></head><body>",
        f"<h1>{e(title)}</h1>",
        f"<p>{len(runs)} runs ({e(status)}): strategies {e(', '.join(spec.strategies))}; "
        f"seeds {e(', '.join(map(str, spec.seeds)))} (the same for every strategy); "
        f"GA {e(json.dumps({k: v for k, v in spec.config.items() if v is not None}))}"
        + (f"; grid axes {e(json.dumps([[k, list(v)] for k, v in spec.axes]))}" if spec.axes else "")
        + f". Sweep wall time {wall:.0f} s over {len(content['sessions'])} session(s); "
        f"GA time summed over runs {cpu:.0f} s.</p>",
        f"<p class='note'>The tables were checked against the {len(runs)} run records before this page was written"
        + (f" ({len(content.get('trimmed', []))} trimmed to their final values and best gait: their curves are "
           f"checked at the last generation only)" if content.get("trimmed") else "")
        + ". The records' hashes are unkeyed: they show accidents and careless edits, not a forger who recomputes "
        "them.</p>",
        "<h2>Fitness over the generations</h2>", fig["fitness"],
        f"<h2>Generations to {content['target']:g} %</h2>",
        "<p class='note'>A run that never reaches the target is censored at its budget: it counts in "
        "<i>runs</i> but not in the median, which is over the runs that reached it. The target is on each "
        "strategy's own scale.</p>",
        _table(content["target_summary"]), fig["target"],
        "<h2>Final fitness</h2>", fig["distributions"],
        "<h2>Paired statistics</h2>",
        "<p class='note'>Wilcoxon signed-rank over the seeds both conditions share; Mann-Whitney U two-sided "
        "(unpaired); Vargha-Delaney A12 = P(a &gt; b) + P(a = b)/2 (0.5: no difference; small / medium / large "
        "beyond 0.56 / 0.64 / 0.71 or below 0.44 / 0.36 / 0.29). No correction for multiple comparisons.</p>",
    ]
    for metric, table in content["comparisons"].items():
        parts += [f"<h3>{e(metric)}: {e(COMPARED[metric])}</h3>", _table(table)]
    parts += [
        "<h2>Behaviour of the best gaits</h2>",
        "<p class='note'>Median [IQR] over seeds. Curvature = |heading change| / distance per cycle; drift and "
        "forward distance from eq. 16 after 100 cycles.</p>",
        _table(content["behaviour"]), fig["paths"],
        "<h2>Evolved gaits against the preset gaits, under every strategy</h2>",
        "<p class='note'>Each column is a strategy's fitness (its defaults). Evolved rows: median over the "
        "condition's best gaits.</p>",
        _table(content["scores"]), _table(content["presets"]),
        "</body></html>",
    ]
    return "\n".join(parts)


def write_report(study_dir: str | os.PathLike, out: str | os.PathLike | None = None,
                 target: float = PAPER_BEST_FITNESS, title: str | None = None,
                 markdown: str | os.PathLike | None = None) -> Path:
    """Write the study's self-contained HTML report (default ``STUDY_DIR/report.html``); returns its path.

    ``markdown``: also write :func:`summary_markdown` to this file.
    """
    study_dir = Path(study_dir)
    content = build_report(study_dir, target)
    inside = out is None  # the default page is a file of the study: no link followed there
    out = Path(out) if out is not None else study_dir / "report.html"
    atomic_write_text(out, render_html(content, title or f"hexlab study {study_dir.name}"),
                      root=study_dir if inside else None, what="report")
    if markdown is not None:
        atomic_write_text(markdown, summary_markdown(content), what="markdown summary")
    return out


def summary_markdown(content: Mapping[str, Any]) -> str:
    """A markdown table of the study, one row per condition (for a README)."""
    runs = _with_abs(content["runs"])
    hits = content["target_summary"].set_index("condition")
    target = content["target"]
    head = ["strategy", "runs", "final fitness (own)", "paper score of best gait",
            f"reached {target:g} % (own)", "abs direction (deg)", "abs heading change (deg/cycle)", "curvature (1/m)",
            "mm per cycle", "steps per cycle", "height std (mm)", "lateral drift @100 (mm)", "forward @100 (mm)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for cond, g in runs.groupby("condition", sort=False):
        h = hits.loc[cond]
        reached = f"{int(h['reached'])}/{int(h['runs'])}"
        if h["reached"]:
            reached += f", median gen {h['median_generation_if_reached']:.0f}"
        cells = [cond, str(len(g)), _median_iqr(g["best_fitness"]), _median_iqr(g["score_paper"]), reached,
                 _median_iqr(g["abs_direction_deg"]), _median_iqr(g["abs_heading_change_deg"]),
                 _median_iqr(g["curvature_per_m"]), _median_iqr(g["rho_mm"]), _median_iqr(g["steps"]),
                 _median_iqr(g["height_std_mm"]), _median_iqr(g["lateral_drift_mm"]), _median_iqr(g["end_y_mm"])]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("Median [IQR] over seeds of each run's best gait. Direction of travel is measured from straight "
                 "ahead; drift (x, right +) and forward distance from eq. 16 after 100 cycles. The fitness "
                 "columns are on each strategy's own scale, except the paper score (the paper's eq. 20 for every gait).")
    return "\n".join(lines) + "\n"
