"""`rp1m-bench leaderboard render`: leaderboard/README.md and a static, sortable leaderboard/index.html."""

from __future__ import annotations

import html
import json
from pathlib import Path

from rp1m_bench.leaderboard.submission import read_submission
from rp1m_bench.render.figures import plot_f1_vs_songs

COLUMNS = [  # key, header, numeric
    ("method", "method", False), ("policy", "policy", False), ("songs", "training songs", True),
    ("id_f1", "in-distribution F1", True), ("ood_f1", "out-of-distribution F1", True),
    ("ood_onset_f1", "OOD onset F1", True), ("inference", "inference", False), ("code", "code", False),
]


def markdown_text(value) -> str:
    """Returns `value` as the text of one Markdown table cell: HTML escaped (GitHub renders raw
    HTML in Markdown), pipes escaped, line breaks as spaces."""
    text = html.escape(" ".join(str(value).split()), quote=False)
    return text.replace("|", "\\|")


def script_json(data) -> str:
    """Returns JSON that is inert inside <script type="application/json">: no `<`, `>` or `&`
    characters, so no `</script>` or `<!--` in the data can end or change the script element."""
    return json.dumps(data).replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def leaderboard_rows(folder: Path) -> list[dict]:
    """Returns one row per submission JSON in `folder/submissions`, best out-of-distribution F1 first."""
    rows = []
    for path in sorted((Path(folder) / "submissions").glob("*.json")):
        data = read_submission(path)
        results = data["results"]
        rows.append({
            "method": data["method"], "policy": data["policy"], "songs": len(data["training_songs"]),
            "id_f1": round(results["in_distribution"]["f1"], 4), "ood_f1": round(results["out_of_distribution"]["f1"], 4),
            "ood_onset_f1": round(results["out_of_distribution"].get("onset_f1", float("nan")), 4),
            "inference": data["inference"] or "-", "code": data["code_version"].get("git") or data["code_version"]["rp1m_bench"],
            "file": path.name,
        })
    return sorted(rows, key=lambda r: -r["ood_f1"])


def plot(rows: list[dict], path: Path) -> Path:
    """Draws the leaderboard's submissions as F1 against their number of training songs."""
    series: dict = {}
    for r in rows:
        series.setdefault((r["policy"], "id"), []).append((r["songs"], r["id_f1"]))
        series.setdefault((r["policy"], "ood"), []).append((r["songs"], r["ood_f1"]))
    return plot_f1_vs_songs(series, path)


_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>rp1m-bench leaderboard</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2rem; color: #222; }}
table {{ border-collapse: collapse; }} th, td {{ padding: .3rem .7rem; border-bottom: 1px solid #ddd; }}
th {{ cursor: pointer; background: #f4f4f4; }} td.num {{ text-align: right; font-variant-numeric: tabular-nums; }}
th.sorted::after {{ content: " ▼"; }}
</style></head>
<body>
<h1>rp1m-bench leaderboard</h1>
<p>Bimanual robot piano playing: key-press F1 of each submission, re-measured by
<code>rp1m-bench leaderboard verify</code>. Click a column to sort.</p>
<table id="board"><thead><tr>{headers}</tr></thead><tbody></tbody></table>
<p><img src="f1_vs_songs.png" alt="F1 against the number of training songs" width="720"></p>
<script id="data" type="application/json">{data}</script>
<script>
const rows = JSON.parse(document.getElementById("data").textContent);
const columns = {columns};
function render(key) {{
  const numeric = columns.find(c => c[0] === key)[2];
  const sorted = [...rows].sort((a, b) => numeric ? b[key] - a[key] : String(a[key]).localeCompare(String(b[key])));
  const body = document.querySelector("#board tbody");
  body.innerHTML = "";
  for (const r of sorted) {{
    const tr = document.createElement("tr");
    for (const [k, , num] of columns) {{
      const td = document.createElement("td");
      td.textContent = num && typeof r[k] === "number" && k !== "songs" ? r[k].toFixed(3) : r[k];
      if (num) td.className = "num";
      tr.appendChild(td);
    }}
    body.appendChild(tr);
  }}
  document.querySelectorAll("#board th").forEach(th => th.classList.toggle("sorted", th.dataset.key === key));
  document.body.dataset.sortedBy = key;
}}
document.querySelectorAll("#board th").forEach(th => th.addEventListener("click", () => render(th.dataset.key)));
render((location.hash.match(/sort=(\\w+)/) || [, "ood_f1"])[1]);
</script>
</body></html>
"""


def render(folder: Path = Path("leaderboard")) -> list[Path]:
    """Writes README.md, index.html and f1_vs_songs.png into `folder`; returns their paths."""
    folder = Path(folder)
    rows = leaderboard_rows(folder)
    png = plot(rows, folder / "f1_vs_songs.png")
    lines = [
        "# rp1m-bench leaderboard", "",
        "Key-press F1 (RoboPianist's per-step metric) of each submission on the 12 in-distribution and 20",
        "out-of-distribution songs, as re-measured by `rp1m-bench leaderboard verify SUBMISSION --checkpoint DIR`.",
        "Submissions are JSON (`schema.json`) in `submissions/`; `rp1m-bench leaderboard render` builds this",
        "page and `index.html`.", "",
        "| " + " | ".join(h for _, h, _ in COLUMNS) + " |",
        "|" + "|".join("---:" if num else "---" for _, _, num in COLUMNS) + "|",
    ]
    for r in rows:
        cells = [f"{r[k]:.3f}" if num and k != "songs" else markdown_text(r[k]) for k, _, num in COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "![F1 against training songs](f1_vs_songs.png)", ""]
    (folder / "README.md").write_text("\n".join(lines))
    headers = "".join(f'<th data-key="{k}">{html.escape(h)}</th>' for k, h, _ in COLUMNS)
    data = script_json(rows)
    page = _PAGE.format(headers=headers, data=data, columns=json.dumps(COLUMNS))
    (folder / "index.html").write_text(page)
    return [folder / "README.md", folder / "index.html", png]
