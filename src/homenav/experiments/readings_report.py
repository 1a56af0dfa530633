"""Report sections on what the numbers are made with: configurations, readings, strong baselines.

* :func:`configurations_md` -- the two named navigation configurations, read from
  :data:`homenav.sim.presets.PRESETS` of the code that ran (so a change shows up by itself).
* :func:`readings_md` -- every open point of the paper with SPEC's reading and the others, which the
  paper's text supports and why (:data:`SUPPORT`; the full argument is docs/readings.md), and the
  affected claims under each reading side by side.
* :func:`baselines_md` -- how the strong fixed-weight baselines were found, their weights, and which
  one was the strongest for each claim judged against it.
"""

from __future__ import annotations

from homenav.experiments import configs
from homenav.experiments.tables import Comparison, values

#: per reading axis: the reading the paper's text supports best, and why (docs/readings.md)
SUPPORT = {
    "look-ahead switching": (
        "neither by the method text; on-arrival by the reported results",
        "Section 2.3 and the caption of Figure 2 define D_p and D_i and say the strategy picks the "
        "waypoint best suited to D_p from the jump points; they do not say when the pick is made, and "
        "both readings fit them. The results tell the two apart: Table 6 has the switches falling "
        "steadily as D_b grows (16 -> 6), Table 10 has 7 switches against 18 for tracking every jump "
        "point. Reselecting every step counts each jump point that comes within D_p as a switch, so the "
        "count stays near the every-jump-point count and hardly moves with D_b; switching on arrival can "
        "show both shapes. SPEC's per-step reading stays the default: the only evidence for the other is "
        "that it can produce the paper's numbers, and adopting a reading for that would be fitting the "
        "reproduction to the result under test. Both are reported.",
    ),
    "moving obstacles": (
        "neither",
        "Section 4.2 gives each of the two movers a start and an end position that do not change and a "
        "speed that varies at random in 0.5-1.0 m/s, and says nothing about what happens at the ends. A "
        "mover shuttling between its ends and one crossing once both fit; speeds that keep varying suit "
        "a mover that keeps moving a little better, but a single 3-4 m crossing already spans several "
        "speed draws. SPEC's shuttling stays the default; both are reported.",
    ),
    "fuzzy distance input": (
        "any obstacle by the definition; movers or ahead by the described behaviour",
        "Section 2.4 defines the input as the smallest distance to the nearest obstacle, the robot's "
        "current safety margin, with no kind of obstacle singled out: walls included, SPEC's reading, "
        "the default. Section 4.3 describes Figure 9 as a high speed weight on clear straight stretches, "
        "an obstacle weight that rises as a moving obstacle comes near and weights that return to "
        "cruising once it has passed. In a small home every pose is near a wall, so the walls-included "
        "input hardly changes and cannot show that; the movers-only and the ahead inputs can. The "
        "definition is explicit and the figure description is not, so the default stays SPEC's; all "
        "three are reported.",
    ),
}
#: the claims each reading axis changes (shown side by side per reading)
AXIS_CLAIMS = {
    "look-ahead switching": ("C6", "C7", "C10", "C19", "C20"),
    "moving obstacles": ("C6", "C7", "C10", "C12", "C12s", "C14", "C19", "C20"),
    "fuzzy distance input": ("C12", "C12s", "C13", "C14", "C14s", "C17", "C18"),
}


def _cell(c: Comparison | None) -> str:
    if c is None:
        return "–"
    if not c.n:
        return f"– ({c.note})"
    from homenav.experiments.text import fmt

    lo, hi = c.ci_pct
    base = f" vs {c.claim.baseline}" if c.claim.cid.endswith("s") else ""
    return f"{fmt(c.change_pct)} % [{fmt(lo)}, {fmt(hi)}]{base} **{c.verdict}**"


def configurations_md() -> list[str]:
    """The named navigation configurations of the code that ran."""
    from homenav.sim.presets import PRESETS

    L = ["## Configurations", ""]
    L.append("Navigation runs in a named configuration (`Scenario.config`, `homenav.sim.presets.PRESETS`), "
             "each filling the DWA, navigator and waypoint-strategy parameters a scenario leaves unset; "
             "read from the code of this run:")
    L.append("")
    L.append("| configuration | role | DWA overrides | navigator overrides | strategy overrides |")
    L.append("|---|---|---|---|---|")
    roles = {"paper": "the paper's method with only the DWA departures it needs to run at all; **the "
                      "verdicts of record**",
             "default": "everything that makes the robot arrive (path critics, costmap, rotation shim, "
                        "recoveries, as tuned); beside, not judged"}
    for name, preset in PRESETS.items():
        L.append(f"| {name} | {roles.get(name, '')} | `{preset.get('dwa', {}) or '{}'}` "
                 f"| `{preset.get('navigator', {}) or '{}'}` | `{preset.get('strategy', {}) or '{}'}` |")
    if len(PRESETS) > 1 and all(v == PRESETS["paper"] for v in PRESETS.values()):
        L.append("")
        L.append("**In the code of this run the configurations are identical**: their episodes are the same "
                 "episode for episode, and the *default* sections repeat the *paper* ones.")
    L.append("")
    return L


def _pick(comps: list[Comparison], cid: str, scope: str, map_name: str) -> Comparison | None:
    return next((c for c in comps if c.claim.cid == cid and c.scope == scope and c.map == map_name), None)


def readings_md(comps: list[Comparison], samp: dict, rows: list) -> list[str]:
    """The readings section: per axis, which reading the text supports and the claims under each."""
    L = ["", "## Readings of the paper", ""]
    L.append("Where the paper's text leaves a point open, SPEC settles it; every other reasonable reading "
             "is a named option, run as its own scope on the same seeds (configuration paper). The "
             "argument for each axis is in docs/readings.md; in short:")
    L.append("")
    L.append("| open point | SPEC's reading (default) | other readings (scope) | the text supports | why |")
    L.append("|---|---|---|---|---|")
    by_axis: dict[str, list] = {}
    for r in configs.READINGS:
        by_axis.setdefault(r.axis, []).append(r)
    for axis, rs in by_axis.items():
        sup, why = SUPPORT[axis]
        others = "; ".join(f"{r.name} (`{r.scope}`)" for r in rs)
        L.append(f"| {axis} | {configs.SPEC_READINGS[axis]} | {others} | {sup} | {why} |")
    main = next((configs.map_label(r.map) for r in rows if r.kind == "episode"), None)
    ran = {r.scope for r in rows}
    if main is None:
        return L + [""]
    for axis, rs in by_axis.items():
        rs = [r for r in rs if r.scope in ran]
        if not rs:
            continue
        L += ["", f"### {axis}: the affected claims under each reading (map {main})", ""]
        head = ["claim", f"SPEC: {configs.SPEC_READINGS[axis]} (paper)"]
        head += [f"{r.name} ({r.scope})" for r in rs]
        L.append("| " + " | ".join(head) + " |")
        L.append("|" + "---|" * len(head))
        for cid in AXIS_CLAIMS[axis]:
            cells = [_pick(comps, cid, "paper", main)] + [_pick(comps, cid, r.scope, main) for r in rs]
            if all(c is None for c in cells):
                continue
            text = next(c.claim.text for c in cells if c is not None)
            L.append(f"| {cid}: {text} | " + " | ".join(_cell(c) for c in cells) + " |")
        if axis == "look-ahead switching":
            L += _table6_by_reading(samp, rows, rs)
    L.append("")
    return L


def _table6_by_reading(samp: dict, rows: list, rs: list) -> list[str]:
    from homenav.experiments import paper
    from homenav.experiments.text import fmt

    t6 = [r for r in rows if r.table == "T6"]
    if not t6:
        return []
    m = t6[0].map
    L = ["", "Table 6 by reading (mean waypoint switches; navigation time on arrivals), beside the "
         "paper's:", "",
         "| D_b | per-step (paper) | " + " | ".join(f"{r.name} ({r.scope})" for r in rs) + " | paper's |",
         "|" + "---|" * (3 + len(rs))]
    for d in configs.BASE_DISTANCES:
        lab = f"D_b={d:.1f}"
        cells = []
        for scope in ["paper", *(r.scope for r in rs)]:
            lst = samp.get(("T6", scope, m, lab), [])
            sw, t = values(lst, "waypoint_switches"), values(lst, "navigation_time_s")
            cells.append(f"{fmt(float(sw.mean())) if len(sw) else '–'} sw, "
                         f"{fmt(float(t.mean())) if len(t) else '–'} s")
        pp = paper.TABLE6.get(lab, {})
        L.append(f"| {d:.1f} | " + " | ".join(cells) +
                 f" | {pp.get('waypoint_switches', '–')} sw, {pp.get('navigation_time_s', '–')} s |")
    return L


def baselines_md(baselines, comps: list[Comparison]) -> list[str]:
    """How the strong baselines were found and which was strongest per claim."""
    from homenav.experiments.text import fmt

    L = ["", "## Strong baselines", ""]
    if baselines is None:
        L.append("Only the paper's classic fixed weights (0.05 : 0.2 : 0.1) ran (`--baselines classic`, "
                 "or no Table 10/11 in this run): no tuned or fuzzy-mean baseline.")
        return L + [""]
    sp = baselines.spec
    n_grid = (sp.grid_divisions + 1) * (sp.grid_divisions + 2) // 2
    L.append(
        f"Configuration **{baselines.config}**. *fixed (tuned)*: the best constant (α, β, γ) of the "
        f"simplex grid of step 1/{sp.grid_divisions} ({n_grid} points) on training maps "
        f"{', '.join(sp.train_maps)} and "
        f"training episode seeds {', '.join(map(str, sp.train_seeds))} (disjoint from every evaluation "
        f"map and seed; checked): every point screened on {sp.screen_seeds} seed(s) per map, the {sp.keep} "
        f"best then on every training seed; the objective of an episode is 1 − {sp.time_penalty:g} · t / "
        f"60 s for an arrival after t seconds and −{sp.time_penalty:g} − 0.5 · min(1, d / L) for a failure "
        "(d the robot's final distance to the goal, L the planned path's length). *fixed (fuzzy mean)*: "
        "the mean of the fuzzy controller's weights over every DWA step of its training episodes (same "
        "maps and seeds), normalised; one per fuzzy distance-input reading. "
        f"{baselines.episodes} training episodes"
        + (" (taken from the tuning cache, `HOMENAV_TUNING_DIR`: none ran now)." if baselines.cached else ".")
    )
    L.append("")
    w = baselines.tuned
    if w is not None:
        L.append(f"- tuned: α = {w.alpha:.3f}, β = {w.beta:.3f}, γ = {w.gamma:.3f}")
    for k, fw in baselines.fuzzy_mean.items():
        L.append(f"- fuzzy mean (distance input {k}): α = {fw.alpha:.3f}, β = {fw.beta:.3f}, "
                 f"γ = {fw.gamma:.3f}")
    L.append("- classic (the paper's, SPEC §4): α = 0.143, β = 0.571, γ = 0.286")
    for k, tr in baselines.training.items():
        L.append(f"- training episodes of {k}: objective {fmt(tr['objective'])}, success "
                 f"{fmt(tr['success'])} (n = {tr['n']})")
    if baselines.candidates:
        L += ["", "Best grid points (training objective; screening on the first seed(s), then all seeds "
              "for the finalists):", "", "| α, β, γ | screening objective (n) | full objective (n) |",
              "|---|---|---|"]
        for c in baselines.candidates[:10]:
            full = f"{fmt(c['objective'])} ({c['n']})" if "objective" in c else "–"
            a, b, g = c["weights"]
            screen = f"{fmt(c['screen_objective'])} ({c['screen_n']})"
            L.append(f"| {a:.2f}, {b:.2f}, {g:.2f} | {screen} | {full} |")
    strong = [c for c in comps if c.claim.cid.endswith("s")]
    if strong:
        L += ["", "The strongest fixed-weight baseline per claim (the one best on the claim's metric on "
              "these evaluation seeds, in the direction the paper claims the treatment improves it; the "
              "hardest for the treatment to beat):", "",
              "| claim | scope / map | strongest baseline | verdict |", "|---|---|---|---|"]
        for c in strong:
            L.append(f"| {c.claim.cid} | {c.scope} / {c.map} | {c.claim.baseline} | **{c.verdict}** |")
    L.append("")
    return L
