"""`rp1m-bench leaderboard render`: leaderboard/README.md and a static, sortable leaderboard/index.html."""

from __future__ import annotations

import html
import json
from pathlib import Path

from rp1m_bench.atomic import write_text
from rp1m_bench.evaluation.paper import PAPER_NAMES, PAPER_SONGS, PAPER_TABLE_2
from rp1m_bench.evaluation.submission import EVAL_SEED, RECORD_SCHEMA, file_sha256, scored_under
from rp1m_bench.leaderboard.submission import MEAN_TOLERANCE, SONG_TOLERANCE, read_submission
from rp1m_bench.render.figures import plot_f1_vs_songs

COLUMNS = [  # key, header, numeric
    ("method", "method", False), ("policy", "policy", False), ("songs", "training songs", True),
    ("id_f1", "in-distribution F1", True), ("ood_f1", "out-of-distribution F1", True),
    ("ood_onset_f1", "OOD onset F1", True),
    ("dataset", "dataset", False),  # what it trained on, as its checkpoint records: rows of one hash compare
    ("inference", "inference", False), ("code", "code", False),
    ("mujoco", "MuJoCo", False),  # the physics that scored it: F1 moves a little between releases
    ("file", "submission", False),  # its name carries the recipe of a grid's cell (e.g. -dart-k8-)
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


RECORDS = "verified"  # the folder of verification records beside submissions/


def _records(folder: Path) -> tuple[dict[str, dict], dict[str, dict]]:
    """Returns the verification records in `folder/verified`, by the sha256 of the submission they
    verified and by file name (a submission's record shares its name)."""
    by_sha, by_name = {}, {}
    for path in sorted((Path(folder) / RECORDS).glob("*.json")):
        record = json.loads(path.read_text())
        if isinstance(record, dict) and record.get("schema") == RECORD_SCHEMA:
            by_sha[record["submission_sha256"]] = by_name[path.name] = record
    return by_sha, by_name


def record_problem(record: dict | None, submission_sha256: str) -> str | None:
    """Why `record` does not verify the submission of these bytes (None when it does): a record counts
    only for the exact bytes it names, measured at the benchmark's evaluation seed."""
    if record is None:
        return "no record of this file"
    if record.get("submission_sha256") != submission_sha256:
        return "the record of other bytes (edited after it was scored?)"
    if record.get("eval_seed") != EVAL_SEED:
        return f"measured at seed {record.get('eval_seed')}, not the benchmark's {EVAL_SEED}"
    return None


def dataset_label(dataset: dict) -> str:
    """A submission's training data in a few characters: "data " and its values' hash (`data_sha256`,
    the same for the same frames on any install) where it has one, else "files " and its files' hash
    (submissions from before the values were hashed), else "-". Two rows compare on one dataset only
    when their labels are equal; the label is the checkpoint's claim, not re-measured."""
    if dataset.get("data_sha256"):
        return f"data {dataset['data_sha256'][:8]}"
    if dataset.get("content_sha256"):
        return f"files {dataset['content_sha256'][:8]}"
    return "-"


def leaderboard_rows(folder: Path) -> tuple[list[dict], list[dict]]:
    """Returns (verified rows, unverified submissions) of `folder/submissions`: a row shows what its
    verification record measured (best out-of-distribution F1 first), never what was claimed; a
    submission without a record of its exact bytes at the benchmark's seed is listed as unverified,
    without scores."""
    records, named = _records(folder)
    rows, unverified = [], []
    for path in sorted((Path(folder) / "submissions").glob("*.json")):
        data = read_submission(path)
        sha = file_sha256(path)
        record = records.get(sha) or named.get(path.name)  # the latter tells an edited file
        why = record_problem(record, sha)
        if why is not None:
            unverified.append({"method": data["method"], "policy": data["policy"], "file": path.name, "why": why})
            continue
        measured = record["results"]
        rows.append({
            "method": data["method"], "policy": data["policy"], "songs": len(data["training_songs"]),
            # as measured: the page rounds once, to 3 places (rounding to 4 first showed 0.2515 as 0.252)
            "id_f1": measured["in_distribution"]["f1"], "ood_f1": measured["out_of_distribution"]["f1"],
            "ood_onset_f1": measured["out_of_distribution"].get("onset_f1", float("nan")),
            "dataset": dataset_label(data["dataset"]),
            "inference": data["inference"] or "-",
            "code": record["code_version"].get("git") or record["code_version"]["rp1m_bench"],
            "mujoco": scored_under(record) or "≤ 4.0.1",  # records before the release was recorded
            "eval_seed": record["eval_seed"], "verified": record["verified"][:10], "file": path.name,
        })
    return sorted(rows, key=lambda r: -r["ood_f1"]), unverified


def _reference_lines(floors: dict | None) -> list[str]:
    lines = ["## Reference rows (not submissions)", "",
             "Reported in the RP1M paper (Table 2), **as reported, not re-measured** here (their OOD songs are "
             "not ours: doing nothing scores about 0.12 on theirs):", "",
             "| policy | split | " + " | ".join(f"{n} songs" for n in PAPER_SONGS) + " |",
             "|---|---|" + "---:|" * len(PAPER_SONGS)]
    for policy, (id_f1, ood_f1) in PAPER_TABLE_2.items():
        for split, values in (("ID", id_f1), ("OOD", ood_f1)):
            lines.append(f"| {PAPER_NAMES[policy]} (paper) | {split} | " + " | ".join(f"{v:.3f}" for v in values) + " |")
    if floors:
        lines += ["", "The floors, measured by the shared evaluator on our splits "
                  f"(`{floors['source']}`):", "", "| actor | in-distribution F1 | out-of-distribution F1 |",
                  "|---|---:|---:|"]
        lines += [f"| {name} | {v['id']:.3f} | {v['ood']:.3f} |" for name, v in floors["actors"].items()]
    return lines + [""]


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
<p>Bimanual robot piano playing: key-press F1 of each submission as measured by its verification
record (<code>rp1m-bench leaderboard verify</code>), never as claimed; episodes seeded from the
benchmark's evaluation seed {seed}. Click a column to sort.</p>
<table id="board"><thead><tr>{headers}</tr></thead><tbody></tbody></table>
<p><img src="f1_vs_songs.png" alt="F1 against the number of training songs" width="720"></p>
{extra}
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


HOW_TO = [
    "## Submitting, and verifying",
    "",
    "- **Submit**: train a policy (`rp1m-bench train`, or any trainer that writes an rp1m checkpoint: "
    "`model.safetensors` + `policy.json`), then `rp1m-bench leaderboard submit CHECKPOINT --method NAME` scores it "
    "and writes the submission JSON (`schema.json`). Open a pull request adding it under `submissions/`, with a "
    "checkpoint location anyone can fetch: a Hugging Face Hub model repo and its revision (commit hash) holding "
    "the checkpoint folder. Checkpoints are safetensors + JSON; nothing in them is executed.",
    "- **Verify** (maintainers): download that revision, then `rp1m-bench leaderboard verify SUBMISSION "
    "--checkpoint DIR --records leaderboard/verified`. It checks the schema, the checkpoint's hash, that "
    "the policy, config, training songs, training seed and dataset match the checkpoint's own policy.json, "
    "that no training song is out-of-distribution, and re-scores the checkpoint on every song at the "
    f"benchmark's evaluation seed ({EVAL_SEED}, whatever the submission says); every claimed split mean must be "
    f"within {MEAN_TOLERANCE} and every claimed song score within {SONG_TOLERANCE} of it (contacts are chaotic: "
    "on another CPU a song re-scores to the same bits or to a nearby value). The record it writes (measured "
    "scores, checkpoint hash, code commit, date) is what this page shows, never the claims; then "
    "`rp1m-bench leaderboard render`.",
    "- **Benchmark grids** (maintainers): `rp1m-bench leaderboard import RESULTS --tag RECIPE` copies a grid's "
    "cells (`rp1m-bench benchmark --results RESULTS`) here as `<policy>-<songs>-RECIPE-s<seed>.json`, each with "
    "the record of the scores the grid measured when it scored that checkpoint at the evaluation seed; it "
    "re-scores nothing, and refuses a cell whose record is not of its exact bytes.",
    "",
]


def render(folder: Path = Path("leaderboard")) -> list[Path]:
    """Writes README.md, index.html and f1_vs_songs.png into `folder` from its verification records;
    returns their paths."""
    folder = Path(folder)
    rows, unverified = leaderboard_rows(folder)
    floors_path = folder / "floors.json"
    floors = json.loads(floors_path.read_text()) if floors_path.exists() else None
    png = plot(rows, folder / "f1_vs_songs.png")
    lines = [
        "# rp1m-bench leaderboard", "",
        "Key-press F1 (RoboPianist's per-step metric) on the 12 in-distribution and 20 out-of-distribution",
        "songs, **as measured by the verification record** of each submission (`verified/`), never as claimed;",
        f"every episode is seeded from the benchmark's evaluation seed {EVAL_SEED}.",
        "`rp1m-bench leaderboard render` builds this page and `index.html`. The dataset column is what each",
        "checkpoint says it trained on: `data` and the hash of its frames' values (equal for the same frames",
        "on any install), or `files` and the hash of its files (older submissions); rows compare as methods",
        "on the same data only where it is equal.", "",
        "| " + " | ".join(h for _, h, _ in COLUMNS) + " |",
        "|" + "|".join("---:" if num else "---" for _, _, num in COLUMNS) + "|",
    ]
    for r in rows:
        cells = [f"{r[k]:.3f}" if num and k != "songs" else markdown_text(r[k]) for k, _, num in COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "![F1 against training songs](f1_vs_songs.png)", ""]
    if unverified:
        lines += ["## Not verified", "", "Submissions without a verification record of their exact file at the "
                  f"evaluation seed {EVAL_SEED}; their claimed scores are not shown.", ""]
        lines += [f"- {markdown_text(u['method'])} ({markdown_text(u['policy'])}, `{u['file']}`): {u['why']}"
                  for u in unverified]
        lines.append("")
    lines += _reference_lines(floors) + HOW_TO
    write_text(folder / "README.md", "\n".join(lines))
    headers = "".join(f'<th data-key="{k}">{html.escape(h)}</th>' for k, h, _ in COLUMNS)
    extra = ""
    if unverified:
        items = "".join(f"<li>{html.escape(u['method'])} ({html.escape(u['policy'])}): {html.escape(u['why'])}</li>"
                        for u in unverified)
        extra += f"<h2>Not verified</h2><p>No verification record; claimed scores not shown.</p><ul>{items}</ul>"
    paper = "".join(f"<tr><td>{html.escape(PAPER_NAMES[policy])} (paper)</td><td>{split}</td>"
                    + "".join(f'<td class="num">{v:.3f}</td>' for v in values) + "</tr>"
                    for policy, (id_f1, ood_f1) in PAPER_TABLE_2.items()
                    for split, values in (("ID", id_f1), ("OOD", ood_f1)))
    extra += ("<h2>Reference rows (not submissions)</h2><p>RP1M paper, Table 2, <b>as reported, not re-measured</b> "
              "(on its own OOD songs).</p><table><tr><th>policy</th><th>split</th>"
              + "".join(f"<th>{n} songs</th>" for n in PAPER_SONGS) + f"</tr>{paper}</table>")
    if floors:
        extra += ("<p>Floors measured by the shared evaluator on our splits:</p><table><tr><th>actor</th>"
                  "<th>in-distribution F1</th><th>out-of-distribution F1</th></tr>"
                  + "".join(f'<tr><td>{html.escape(n)}</td><td class="num">{v["id"]:.3f}</td>'
                            f'<td class="num">{v["ood"]:.3f}</td></tr>' for n, v in floors["actors"].items())
                  + "</table>")
    page = _PAGE.format(headers=headers, data=script_json(rows), columns=json.dumps(COLUMNS), seed=EVAL_SEED,
                        extra=extra)
    write_text(folder / "index.html", page)
    return [folder / "README.md", folder / "index.html", png]
