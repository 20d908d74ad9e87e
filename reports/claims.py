"""The paper's claims against the committed rows: reports/claims.md, and its summary between the markers
`<!-- claims:start -->` and `<!-- claims:end -->` in reports/reproduction.md and README.md (where present).

  python reports/claims.py                      # writes them (reports/make-claims.sh)
  python reports/claims.py provenance DIR ...   # a table's provenance lines (reports/make-reproduction.sh)

One line per claim: the paper's numbers (algorithms/data/rdhrl_paper.json, the paper's text for Table 11 and
Fig. 3), the harness's (final evaluation, mean ± std over finished seeds), the difference A − B paired by seed
id with its 95 % CI and the p of a paired t-test (`harness.report.paired_comparison`), and one word: "ahead"
or "below" only where p < 0.05, "level within noise" otherwise.
"""

from __future__ import annotations

import math
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace
from datetime import datetime
from functools import cache
from pathlib import Path
from typing import Any

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from harness.paper import find_preset  # noqa: E402
from harness.report import final_scores, paired_comparison  # noqa: E402
from harness.report.columns import with_keys  # noqa: E402
from harness.results import data_entries, load_results, manifest_records, run_source  # noqa: E402

START, END = "<!-- claims:start -->", "<!-- claims:end -->"
ALPHA = 0.05
TARGET_CHANGE = "f44500f"  # the HIQL-family target value (HIQL, GC-IQL, RD-HRL, RD-HGCBC) changed here
RUNS = "reports/runs"
MAIN = (  # the main table's sources, as reports/make-reproduction.sh reads them
    f"{RUNS}/main-pointmaze",
    f"{RUNS}/main-antmaze-medium:gcbc,gciql,hiql",
    f"{RUNS}/main-antmaze-medium-rdhrl-xy",
    f"{RUNS}/main-antmaze-large",
    f"{RUNS}/main-manipspace",
)
MAIN_TASKS = (
    "pointmaze-large-navigate",
    "pointmaze-large-stitch",
    "pointmaze-giant-stitch",
    "antmaze-medium-navigate",
    "antmaze-medium-stitch",
    "antmaze-large-navigate",
    "scene-play",
    "puzzle-3x3-play",
)
ABLATION = (f"{RUNS}/ablation", f"{RUNS}/main-pointmaze")
ABLATION_TASKS = ("pointmaze-medium-stitch", "pointmaze-large-stitch")
SWEEP_TASK = ("pointmaze-medium-stitch",)
ULTRA = ("antmaze-ultra-play", "antmaze-ultra-diverse")
D4RL_ANTMAZE = tuple(f"antmaze-{m}-{d}" for m in ("medium", "large", "ultra") for d in ("diverse", "play"))
PAPER_TASKS = {  # our task's maze -> the paper's tasks of that maze (none: the paper has no such task)
    "antmaze-medium": ("antmaze-medium-diverse", "antmaze-medium-play"),
    "antmaze-large": ("antmaze-large-diverse", "antmaze-large-play"),
}
PAPER_TEXT = {  # claims whose numbers the paper prints outside rdhrl_paper.json
    "table11": "ultra-play 72.9 vs 60.3, 56.6; ultra-diverse 81.1 vs 64.3, 62.0 (its strictest ≥ 3 vs ≥ 2, ≥ 1;"
    " this data's thresholds are one higher: `reproduction.md`, Sweeps)",
    "fig3": "ahead at every H (a figure; no numbers printed)",
}


@dataclass(frozen=True)
class Claim:
    """One comparison the paper makes: A − B on `tasks`, from the rows of `sources`.

    table: the paper's table ("table1", ...); claim: what the paper says, in words; a, b: column keys
    ("rdhrl", "rdhrl[n_clusters=60]"); paper: (column A, column B, the paper's tasks) in the paper's
    table, or None where PAPER_TEXT has the numbers."""

    table: str
    claim: str
    a: str
    b: str
    tasks: tuple[str, ...]
    sources: tuple[str, ...]
    paper: tuple[str, str, tuple[str, ...]] | None


def _paper_of(task: str) -> tuple[str, ...]:
    """The paper's tasks of our task's maze (none: the paper has no such task)."""
    return next((t for maze, t in PAPER_TASKS.items() if task.startswith(maze)), ())


def _pairs(table: str, a: tuple[str, str], b: tuple[str, str], sources: tuple[str, ...], paper: bool) -> Claim:
    """A claim over the ablation and sweep tasks: `a`, `b` are (column key, the paper's column name)."""
    tasks = ABLATION_TASKS if table in ("table2", "table7") else SWEEP_TASK
    spec = (a[1], b[1], D4RL_ANTMAZE if table == "table2" else ULTRA) if paper else None
    return Claim(table, f"{a[1]} > {b[1]}", a[0], b[0], tasks, sources, spec)


def claims() -> list[Claim]:
    """Every claim the committed rows test, in the paper's order."""
    main = [
        Claim("table1", "RD-HRL > HIQL", "rdhrl", "hiql", (t,), MAIN, ("RD-HRL", "HIQL", _paper_of(t)))
        for t in MAIN_TASKS
    ]
    flat = [t for t in MAIN_TASKS if t != "antmaze-large-navigate"]  # GCBC, GC-IQL did not run there
    for algo, name in (("gciql", "GC-IQL"), ("gcbc", "GCBC")):
        main += [
            Claim("table6", f"RD-HRL > {name}", "rdhrl", algo, (t,), MAIN, ("RD-HRL", name, _paper_of(t))) for t in flat
        ]
    rdhrl, hiql, ti = ("rdhrl", "RD-HRL"), ("hiql", "HIQL"), ("rdhrl-ti", "RD-HRL-TI")
    ablation = [
        _pairs("table2", rdhrl, (f"rdhrl-{v}", f"RD-HRL-{v.upper()}"), ABLATION, True)
        for v in ("tre", "hp", "te", "cu")
    ]
    ablation.append(_pairs("table2", ("rdhrl-tre", "RD-HRL-TRE"), hiql, ABLATION, True))  # "on most tasks"
    ablation += [_pairs("table7", rdhrl, ti, ABLATION, True), _pairs("table7", ti, hiql, ABLATION, True)]
    ablation[-1] = replace(ablation[-1], claim="RD-HRL-TI level with HIQL")
    ti_every = ("rdhrl-ti[te_starts=every-state]", "RD-HRL-TI")  # TE trained from every state (rdhrl-fidelity2.md)
    every = _pairs("table7", ti_every, hiql, (f"{RUNS}/fidelity2-ti",), True)
    ablation.append(replace(every, claim="RD-HRL-TI level with HIQL (TE at every state)"))
    n60 = ("rdhrl[n_clusters=60]", "N = 60")
    sweeps = [_pairs("table8", n60, (f"rdhrl[n_clusters={n}]", f"N = {n}"), (f"{RUNS}/sweep-n-clusters",), True)
              for n in (10, 20, 40, 100)]  # fmt: skip
    fdi4 = ("rdhrl[min_future_clusters=4]", "FDI·N + 2 ≥ 4 (the strictest here)")
    sweeps += [_pairs("table11", fdi4, (f"rdhrl[min_future_clusters={k}]", f"≥ {k}"), (f"{RUNS}/sweep-fdi",), False)
               for k in (3, 2)]  # fmt: skip
    sweeps += [_pairs("fig3", (f"rdhrl[waysteps={h}]", f"RD-HRL at H = {h}"), (f"hiql[waysteps={h}]", "HIQL"),
                      (f"{RUNS}/sweep-waysteps",), False) for h in (10, 25, 50)]  # fmt: skip
    hgcbc = [Claim("table10", "RD-HGCBC > HGCBC", "rdhgcbc", "hgcbc", (t,), MAIN, ("RD-HGCBC", "HGCBC", ULTRA))
             for t in MAIN_TASKS[:3]]  # fmt: skip
    return main + ablation + sweeps + hgcbc


NOT_TESTED = (  # (the paper's claim, why the harness has no rows for it)
    ("Table 1, 2, 6 on D4RL antmaze (medium, large, ultra)", "no D4RL data here: OGBench's protocols, generated here"),
    ("Table 1, 6 on kitchen and CALVIN", "suites exist, no committed rows (their data files are not on this machine)"),
    ("Table 1's PlanDQ, MSCP, V-ADT, DTAMP, HD-DA, HILP, HILP-Plan, DiffuserLite; Table 6's GC-POR", "not implemented"),
    ("Table 3 (RD-HRL vs RD-HRL-TRE on manipulation)", "no RD-HRL-TRE rows on a manipulation task"),
    ("Table 5 (visual procgen-500)", "no visual suite"),
    ("Table 7, 8, 11, Fig. 3 on antmaze-ultra", "run on pointmaze only (the cheapest tasks with RD-HRL's lead)"),
    ("Table 8 at N = 80", "not in the sweep (10, 20, 40, 60, 100)"),
    ("Fig. 3 above H = 50 (HIQL falls)", "not in the sweep (10, 25, 50)"),
    ("Table 9 (updates/s)", "a cost, not a score: `reproduction.md`, cost section, on this CPU"),
    ("Table 10 on antmaze-ultra", "run on the pointmaze tasks only"),
    ("Fig. 11 (HAC vs RD-HAC)", "not implemented"),
)  # fmt: skip


def word(mean_diff: float, p_value: float) -> str:
    """The reading: "ahead" / "below" where the paired test's p < ALPHA (by the sign of A − B), else "level within
    noise" (p of NaN too: fewer than 2 pairs, or every pair's difference the same)."""
    if pd.notna(p_value) and p_value < ALPHA:
        return "ahead" if mean_diff > 0 else "below"
    return "level within noise"


def paper_numbers(table: str, spec: tuple[str, str, tuple[str, ...]] | None) -> str:
    """The paper's A vs B (A − B) on its tasks: each task where it has at most two, else the range."""
    if spec is None:
        return PAPER_TEXT[table]
    col_a, col_b, tasks = spec
    if not tasks:
        return "none on this task"
    scores = find_preset("main")[0].reference["tables"][table]["scores"]
    pairs = [(t, scores[col_a][t]["mean"], scores[col_b][t]["mean"]) for t in tasks]
    if len(pairs) <= 2:
        return "; ".join(f"{t.removeprefix('antmaze-')} {a:.1f} vs {b:.1f} ({_signed(a - b)})" for t, a, b in pairs)
    deltas = [a - b for _, a, b in pairs]
    mean, span = sum(deltas) / len(deltas), f"{_signed(min(deltas))} to {_signed(max(deltas))}"
    return f"{span} over its {len(deltas)} antmaze tasks (mean {_signed(mean)})"


@cache
def scores_of(sources: tuple[str, ...]) -> pd.DataFrame:
    """Each finished cell's final score (`final_scores`) of `sources`, with its column key."""
    scores = with_keys(final_scores(load_results(sources)))
    return scores[scores["finished"].astype(bool)]


def _signed(value: float) -> str:
    return f"{value:+.1f}".replace("-", "−")


def _p(value: float) -> str:
    """p with two significant digits (two decimals from 0.1 on, an exponent below 0.001, a third where two would
    round a p below ALPHA up to it); '–' where undefined."""
    if pd.isna(value):
        return "–"
    if value < 0.001:
        return f"{value:.1e}".replace("-", "−")
    digits = max(2, 1 - math.floor(math.log10(value)))
    digits += value < ALPHA <= round(value, digits)  # never round a p below ALPHA up to it
    return f"{value:.{digits}f}"


def _seeds(seeds: Sequence[int]) -> str:
    s = sorted(set(seeds))
    return f"{s[0]}–{s[-1]}" if s == list(range(s[0], s[-1] + 1)) and len(s) > 1 else ", ".join(map(str, s))


def _mean_std(part: pd.Series) -> str:
    return f"{part.mean():.1f} ± {part.std():.1f}" if len(part) > 1 else f"{part.mean():.1f}"


def claim_lines(claim: Claim, scores: pd.DataFrame) -> list[dict[str, str]]:
    """One line per task of `claim` (where both columns have finished cells), plus the pooled pairs where it
    has several tasks: the numbers claims.md prints."""
    mine = scores[scores["task"].isin(claim.tasks) & scores["key"].isin([claim.a, claim.b])]
    if mine["key"].nunique() < 2:
        return []
    paired = paired_comparison(mine, claim.a, claim.b)
    out = []
    for r in paired.itertuples():
        part = mine if r.task not in claim.tasks else mine[mine["task"] == r.task]
        both = part.groupby(["task", "seed"])["key"].transform("nunique") == 2
        part = part[both]
        a, b = (part.loc[part["key"] == k, "score"] for k in (claim.a, claim.b))
        ci = "–" if pd.isna(r.ci_low) else f"[{_signed(r.ci_low)}, {_signed(r.ci_high)}]"
        steps = sorted({f"{s // 1000}k" for s in part["step"]}, key=lambda x: int(x[:-1]))
        out.append(
            {
                "table": claim.table,
                "claim": claim.claim,
                "paper": paper_numbers(claim.table, claim.paper) if r.task in claim.tasks else "",
                "a": _mean_std(a),
                "b": _mean_std(b),
                "diff": _signed(r.mean_diff),
                "ci": ci,
                "p": _p(r.p_value),
                "word": word(r.mean_diff, r.p_value),
                "task": "pooled pairs" if r.task not in claim.tasks else r.task,
                "budget": f"{', '.join(sorted(set(part['profile'])))}, {' / '.join(steps)}",
                "seeds": f"{_seeds(part['seed'])} ({r.pairs} pairs)",
                "runs": ", ".join(f"`{Path(d).name}`" for d in sorted(set(part["run_dir"]))),
            }
        )
    return out


COLUMNS = (  # claims.md's columns: (header, key of a claim line)
    ("paper's table", "table"),
    ("claim (A > B)", "claim"),
    ("task", "task"),
    ("paper: A vs B (A − B)", "paper"),
    ("here: A", "a"),
    ("here: B", "b"),
    ("A − B", "diff"),
    ("95 % CI", "ci"),
    ("p", "p"),
    ("reading", "word"),
    ("budget", "budget"),
    ("seeds", "seeds"),
    ("run dirs", "runs"),
)
TABLE_NAMES = {"table1": "Table 1", "table2": "Table 2", "table6": "Table 6", "table7": "Table 7",
               "table8": "Table 8", "table10": "Table 10", "table11": "Table 11", "fig3": "Fig. 3"}  # fmt: skip


def _markdown(lines: Sequence[dict[str, str]], columns: Sequence[tuple[str, str]]) -> list[str]:
    out = ["| " + " | ".join(h for h, _ in columns) + " |", "|" + "---|" * len(columns)]
    for line in lines:
        cells = [TABLE_NAMES.get(line[k], line[k]) if k == "table" else line[k] for _, k in columns]
        out.append("| " + " | ".join(cells) + " |")
    return out


def all_lines() -> list[dict[str, str]]:
    """Every claim's lines, in the paper's order."""
    return [line for c in claims() for line in claim_lines(c, scores_of(c.sources))]


def tally(lines: Sequence[dict[str, str]]) -> str:
    """'N comparisons: a ahead, l level within noise, b below' over the per-task lines (pooled ones left out)."""
    per_task = [line["word"] for line in lines if line["task"] != "pooled pairs"]
    counts = {w: per_task.count(w) for w in ("ahead", "level within noise", "below")}
    return f"{len(per_task)} per-task comparisons: " + ", ".join(f"{n} {w}" for w, n in counts.items())


def summary(lines: Sequence[dict[str, str]]) -> str:
    """The headline block: Table 1's rows (RD-HRL − HIQL per task) and the tally of every claim."""
    head = [line for line in lines if line["table"] == "table1"]
    cols = (("task", "task"), ("RD-HRL", "a"), ("HIQL", "b"), ("RD-HRL − HIQL", "diff"), ("95 % CI", "ci"),
            ("p", "p"), ("reading", "word"), ("budget", "budget"), ("seeds", "seeds"))  # fmt: skip
    return "\n".join(
        [
            "Does RD-HRL beat HIQL here (the paper's Table 1 claim, on the tasks run here)? Final evaluation,"
            " success in %, mean ± std over seeds; the difference paired by seed, p of a paired t-test;"
            f' "ahead"/"below" only where p < {ALPHA}. Generated by `reports/make-claims.sh` from the'
            " committed rows; every claim, with the paper's numbers: `reports/claims.md`.",
            "",
            *_markdown(head, cols),
            "",
            f"Every claim tested ({tally(lines)}): `reports/claims.md`.",
        ]
    )


def document(lines: Sequence[dict[str, str]]) -> str:
    """reports/claims.md."""
    runs = sorted({c.sources for c in claims()})
    dirs = sorted({s for group in runs for s in group})
    return "\n".join(
        [
            "# The paper's claims, tested on the committed rows",
            "",
            "Generated by `reports/make-claims.sh` (`reports/claims.py`) from the rows under `reports/runs/`; do not"
            " edit by hand. One line per claim and task:",
            "",
            "- A and B are the claim's two columns (A > B is what the paper reports, except where it says level).",
            '- "paper": the paper\'s numbers on its own tasks (D4RL antmaze; the paper has no pointmaze or OGBench'
            " manipulation task, so the tasks differ from these).",
            '- "here": the final evaluation, success in %, mean ± std over the finished seeds both columns have.',
            "- A − B: paired by seed id, with the 95 % CI and p of a paired t-test"
            " (`harness.report.paired_comparison`); a claim over several tasks adds its pooled pairs.",
            f'- "reading": ahead / below only where p < {ALPHA}, level within noise otherwise (also where p is'
            " undefined: fewer than 2 pairs, or every pair's difference the same).",
            "- Budget: profile, training updates. At the `cpu` profile that is about 1/160 of the paper's samples"
            " (50k updates at batch 128 against 1M at 1024), so these compare methods at equal cost, not the paper's"
            " numbers.",
            "",
            tally(lines) + ".",
            "",
            *_markdown(lines, COLUMNS),
            "",
            "## Not tested here",
            "",
            "| the paper's claim | why |",
            "|---|---|",
            *(f"| {c} | {why} |" for c, why in NOT_TESTED),
            "",
            "## Provenance",
            "",
            *(f"- {line}" for line in provenance_lines(dirs)),
            "",
        ]
    )


def _git(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)


@cache
def _before_change(revision: str) -> bool:
    """Whether `revision` predates TARGET_CHANGE (is not its descendant)."""
    found = _git("merge-base", "--is-ancestor", TARGET_CHANGE, revision)
    if found.returncode not in (0, 1):
        raise SystemExit(
            f"git cannot compare {revision} with {TARGET_CHANGE} (a full clone is needed): {found.stderr.strip()}"
        )
    return found.returncode == 1


def _row_commits(run_dir: Path) -> dict[str, list[datetime]]:
    """cell id -> the times of the commits that last wrote each of its rows, oldest first (uncommitted: none)."""
    log = _git("log", "--diff-filter=AM", "--format=@%cI", "--name-only", "--", str(run_dir.relative_to(ROOT) / "rows"))
    latest: dict[str, datetime] = {}
    when = None
    for line in log.stdout.splitlines():  # newest commit first: a row's first mention is its last write
        if line.startswith("@"):
            when = datetime.fromisoformat(line[1:])
        elif line and when is not None:
            latest.setdefault(line, when)
    times: dict[str, list[datetime]] = {}
    for row, t in latest.items():
        times.setdefault(Path(row).parent.name, []).append(t)
    return {cell: sorted(t) for cell, t in times.items()}


def trained_by(records: Sequence[dict[str, Any]], commits: Sequence[datetime]) -> list[dict[str, Any]]:
    """The records in force (latest started) from a cell's first row's commit to its last one's; all of them
    where its rows are not committed or no record started before them."""
    starts = [datetime.fromisoformat(r.get("started", "")) if r.get("started") else None for r in records]

    def in_force(t: datetime) -> int | None:
        return max((i for i, s in enumerate(starts) if s is not None and s <= t), default=None)

    first, last = (in_force(commits[0]), in_force(commits[-1])) if commits else (None, None)
    return list(records) if first is None or last is None else list(records[first : last + 1])


CPUS = {  # a platform's kernel (manifest.json's machine.platform) -> its CPU (reports/README.md, "The machine")
    "Linux-6.18.44-": "Intel Xeon",
    "Linux-7.3.0-": "AMD EPYC with AVX-512",
}


def _machine(m: dict[str, Any]) -> str:
    """'an Intel Xeon (`platform`; numerics not recorded)': a record's machine as its manifest says."""
    machine = m.get("machine", {})
    platform = machine.get("platform", "?")
    cpu = next((c for prefix, c in CPUS.items() if platform.startswith(prefix)), "an unknown CPU")
    numerics = machine.get("numerics")
    how = ", ".join(f"{k} {v}" for k, v in sorted(numerics.items())) if numerics else "numerics not recorded"
    xla = f", XLA_FLAGS {machine['xla_flags']}" if machine.get("xla_flags") else ""
    return f"{cpu} (`{platform}`; {how}{xla})"


def _rule(revisions: Sequence[str]) -> str:
    before = {_before_change(r) for r in revisions}
    return (
        {True: "before", False: "after"}[before.pop()] + f" {TARGET_CHANGE}"
        if len(before) == 1
        else f"across {TARGET_CHANGE}"
    )


def _cells_text(cells: Sequence[dict[str, Any]]) -> str:
    """'TASK: algo (n), algo (n); TASK: ...' for a group of cells."""
    out = []
    for task in sorted({c["task"] for c in cells}):
        algos = [c["algo"] for c in cells if c["task"] == task]
        out.append(f"{task}: " + ", ".join(f"{a} ({algos.count(a)})" for a in sorted(set(algos))))
    return "; ".join(out)


def provenance_lines(sources: Sequence[str]) -> list[str]:
    """Per run source: its cells with rows grouped by the machines of the records that trained them
    (`trained_by`, each row dated by its commit) and by whether those records' revisions predate
    TARGET_CHANGE, each group's tasks, algorithms (cells) and revisions; then its cells with no dataset
    fingerprint in any record."""
    out = []
    for arg in sources:
        source = run_source(arg)
        path = source.path if source.path.is_absolute() else ROOT / source.path
        records, commits = manifest_records(path), _row_commits(path)
        cells = {
            cid: e["cell"]
            for r in records
            for cid, e in r.get("cells", {}).items()
            if source.keeps(e["cell"]["algo"]) and (path / "rows" / cid).is_dir()
        }
        groups: dict[tuple[str, tuple[str, ...]], tuple[list[str], dict[int, str]]] = {}
        for cid in sorted(cells):
            where = trained_by(records, commits.get(cid, []))
            revs = [r.get("git_revision", "?")[:7] for r in where]
            ids, seen = groups.setdefault((_rule(revs), tuple(dict.fromkeys(map(_machine, where)))), ([], {}))
            ids.append(cid)
            seen.update({records.index(r): r.get("git_revision", "?")[:7] for r in where})
        name = f"`{source.path.name}`" + (f" ({', '.join(sorted(source.algos))} only)" if source.algos else "")
        for (rule, machines), (ids, revs) in sorted(groups.items()):
            out.append(
                f"{name}, {_cells_text([cells[c] for c in ids])}: trained at git"
                f" {', '.join(dict.fromkeys(v for _, v in sorted(revs.items())))} ({rule}),"
                f" on {' then '.join(machines)}"
            )
        no_data = [cid for cid in cells if not data_entries(records).get(cid)]
        if no_data:
            out.append(f"{name}: {len(no_data)} of {len(cells)} cells have no dataset fingerprint")
    return out


def with_block(text: str, block: str) -> str:
    """`text` with what lies between its START and END lines replaced by `block` (text unchanged if absent)."""
    head, sep, rest = text.partition(START + "\n")
    if not sep or END not in rest:
        return text
    return head + START + "\n" + block + "\n" + END + rest.partition(END)[2]


OUTPUTS = ("reports/claims.md", "reports/reproduction.md", "README.md")


def expected() -> dict[str, str]:
    """Each output's text as the committed rows make it (a file without the markers: its current text)."""
    lines = all_lines()
    block = summary(lines)
    out = {"reports/claims.md": document(lines)}
    for name in OUTPUTS[1:]:
        out[name] = with_block((ROOT / name).read_text(), block)
    return out


def main(argv: Sequence[str]) -> None:
    if argv[:1] == ["provenance"]:
        print("\n".join(f"- {line}" for line in provenance_lines(argv[1:])))
        return
    for name, text in expected().items():
        path = ROOT / name
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
            print(f"wrote {name}")


if __name__ == "__main__":
    main(sys.argv[1:])
