"""The demo's report: one self-contained HTML page (figures embedded), one section per experiment
with VET beside the baseline, the metrics, and each of the paper's claims checked with numbers."""
import base64
import html
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

Key = Tuple[str, str]   # (scenario, controller)

STYLE = """body{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:1em 0}
td,th{border:1px solid #bbb;padding:4px 8px;text-align:right}
th{background:#eef}td:first-child,th:first-child{text-align:left}
.yes{color:#070}.no{color:#b00;font-weight:bold}.na{color:#777}
.pair{display:grid;grid-template-columns:1fr 1fr;gap:12px}.pair img{width:100%}
h2{border-bottom:2px solid #ccd}"""

FIGURES = ("trajectories", "distance", "tether")


def _img(path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return '<img alt="%s" src="data:image/png;base64,%s">' % (html.escape(Path(path).stem), data)


def gaps_text(m: dict) -> str:
    """'complete', or how many gaps and missing samples the run's topics have."""
    if not m.get("gaps"):
        return "complete"
    missing = sum(c["missing_samples"] for c in m["topics"].values())
    return "%d gaps, %d samples missing" % (m["gaps"], missing)


def _recorded(m: dict) -> str:
    """The 'recorded' cell: a run with gaps is flagged (its metrics leave those instants out)."""
    text = gaps_text(m)
    return '<td class="%s">%s</td>' % ("yes" if text == "complete" else "no", html.escape(text))


def _metrics_rows(rows: Sequence[Tuple[str, Optional[dict]]]) -> str:
    head = ("<tr><th>run</th><th>max distance (m)</th><th>final (m)</th><th>formation</th>"
            "<th>recovery (s)</th><th>mission</th><th>LoS lost U / S (s)</th><th>PnP RMS (m)</th>"
            "<th>real-time factor</th><th>recorded</th></tr>")
    body = []
    for name, m in rows:
        if m is None:
            body.append('<tr><td>%s</td><td colspan="9" class="no">failed</td></tr>'
                        % html.escape(name))
            continue
        pnp = (m.get("pnp_reconstruction") or {}).get("error")
        body.append("<tr><td>%s</td><td>%.3f</td><td>%.3f</td><td>%s</td><td>%s</td><td>%s</td>"
                    "<td>%.1f / %.1f</td><td>%s</td><td>%.1fx</td>%s</tr>" % (
                        html.escape(name), m["max_projected_distance_m"],
                        m["final_projected_distance_m"],
                        "broken" if m["formation_broken"] else "kept",
                        "-" if m["recovery_time_s"] is None else "%.1f" % m["recovery_time_s"],
                        "done" if m["mission_completed"] else "not done",
                        m["los_lost_s"]["auv"], m["los_lost_s"]["asv"],
                        "-" if pnp is None else "%.3f" % pnp["horizontal_rms_m"],
                        m.get("real_time_factor", float("nan")), _recorded(m)))
    return "<table>%s%s</table>" % (head, "".join(body))


def write_report(path: Path, scenarios: Dict[str, str],
                 runs: Dict[Key, Tuple[Path, Optional[dict]]],
                 claims: List[Tuple[str, Optional[bool], str]], failures: Dict[Key, str],
                 campaign: Optional[Tuple[Path, List[str], Dict]] = None,
                 waters: Optional[Tuple[Path, List[str]]] = None) -> Path:
    """scenarios: name -> description; runs: (scenario, controller) -> (run directory, metrics);
    campaign: (its survival figure, its summary lines, its settings); waters: the campaign in
    every water (its figure and summary lines)."""
    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>CAVES: the paper's "
             "experiments in simulation</title><style>%s</style></head><body>" % STYLE,
             "<h1>CAVES: the paper's experiments in simulation, VET against the baseline</h1>",
             "<h2>The paper's claims</h2><table><tr><th>claim</th><th>held</th><th>ours</th></tr>"]
    for claim, held, numbers in claims:
        parts.append('<tr><td>%s</td><td class="%s">%s</td><td>%s</td></tr>' % (
            html.escape(claim), "na" if held is None else ("yes" if held else "no"),
            "n/a" if held is None else ("yes" if held else "NO"), html.escape(numbers)))
    parts.append("</table>")
    for scenario, description in scenarios.items():
        parts.append("<h2>%s</h2><p>%s</p>" % (html.escape(scenario), html.escape(description)))
        controllers = [c for s, c in runs if s == scenario]
        parts.append(_metrics_rows([(c, runs[scenario, c][1]) for c in controllers]))
        for key in [(scenario, c) for c in controllers if (scenario, c) in failures]:
            parts.append('<p class="no">%s failed: %s</p>' % (key[1], html.escape(failures[key])))
        figures = list(FIGURES) + (["velocities"] if scenario.startswith("exp1") else [])
        for figure in figures:
            cells = []
            for c in controllers:
                directory, metrics = runs[scenario, c]
                png = directory / ("%s.png" % figure)
                figure_html = _img(png) if metrics and png.exists() else "no figure"
                cells.append("<div><b>%s</b><br>%s</div>" % (c, figure_html))
            parts.append('<div class="pair">%s</div>' % "".join(cells))
    if campaign is not None:
        png, lines, settings = campaign
        parts.append("<h2>Campaign: survival against push size</h2><p>%d randomised variants of "
                     "%s (seed %d): a 2 s push on U of 5-25 N in any horizontal direction, in half "
                     "of them a 1-5 s blackout of U's camera; each run with VET and its recovery, "
                     "the paper's VET (recovery off) and the baseline.</p>"
                     % (settings["trials"], html.escape(settings["scenario"]), settings["seed"]))
        parts.append("<pre>%s</pre>%s" % (html.escape("\n".join(lines)),
                                          _img(png) if Path(png).exists() else "no figure"))
    if waters is not None:
        png, lines = waters
        parts.append("<h2>Survival against the water</h2><p>The same campaign in each water "
                     "preset of config/sim.yaml, and in waters of c bisected between the last "
                     "a controller holds and the first it breaks in (c=...), the geometric "
                     "cameras detecting at the render mode's measured rate for the optical "
                     "depth of the patch of water each tag is seen through "
                     "(docs/simulation.md).</p>")
        parts.append("<pre>%s</pre>%s" % (html.escape("\n".join(lines)),
                                          _img(png) if Path(png).exists() else "no figure"))
    parts.append("</body></html>")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(parts), encoding="utf-8")
    return path
