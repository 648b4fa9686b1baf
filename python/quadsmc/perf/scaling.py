"""The vector env's scaling plot: ``python -m quadsmc.perf.scaling RUN.jsonl OUT.png``.

``RUN.jsonl`` is what ``cargo run --release --example vec_scaling`` prints (one JSON object per
line: workload, N, substeps, threads, physics steps/s, KiB per env); ``make bench-scaling``
runs both. The figure has throughput against N for each workload, substep count and thread
count, and the memory per env against N."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, Optional, Sequence


def load(path: Path) -> list[dict[str, Any]]:
    """The rows of a ``vec_scaling`` run (lines that are not JSON objects are skipped)."""
    rows = []
    for line in Path(path).read_text().splitlines():
        line = line.strip()
        if line.startswith("{"):
            rows.append(json.loads(line))
    if not rows:
        raise ValueError(f"{path}: no vec_scaling rows (JSON lines) found")
    return rows


def plot(rows: Sequence[dict[str, Any]], out: Path, title: Optional[str] = None) -> Path:
    """Writes the scaling figure of `rows` to `out` (PNG)."""
    from quadsmc._optional import require

    matplotlib = require("matplotlib", "render", "the scaling plot")
    matplotlib.use("Agg")
    plt = require("matplotlib.pyplot", "render", "the scaling plot")

    fig, (cpu, ax, mem) = plt.subplots(1, 3, figsize=(15, 4.4), width_ratios=[1.6, 1.6, 1])
    styles = {"flight": "-", "ground": "--"}
    colors = {1: "tab:blue", 10: "tab:orange"}
    markers = {1: "o", 2: "s"}
    keys = sorted({(r["workload"], r["substeps"], r["threads"]) for r in rows})
    backend = rows[0].get("backend", "rapier")
    panels = [(cpu, "physics_steps_per_cpu_s", "physics steps per CPU second (millions)",
               f"{backend}: cost of a step (1 thread)"),
              (ax, "physics_steps_per_s", "physics steps per wall second (millions)",
               title or f"{backend}: throughput (wall clock, shared machine)")]
    for panel, key, ylabel, ptitle in panels:
        for w, k, t in keys:
            if key == "physics_steps_per_cpu_s" and t != 1:
                continue  # CPU time of a pool counts its idle spinning too
            pts: list[tuple[int, float]] = sorted(
                (int(r["num_envs"]), float(r[key])) for r in rows
                if (r["workload"], r["substeps"], r["threads"]) == (w, k, t)
                and r.get(key) is not None)
            if not pts:
                continue
            panel.plot([p[0] for p in pts], [p[1] / 1e6 for p in pts], styles.get(w, ":"),
                       color=colors.get(k, "tab:gray"), marker=markers.get(t, "x"),
                       label=f"{w}, {k} substep{'s' if k > 1 else ''}, "
                             f"{t} thread{'s' if t > 1 else ''}")
        panel.set_xscale("log", base=2)
        panel.set_xlabel("environments N")
        panel.set_ylabel(ylabel)
        panel.set_ylim(bottom=0)
        panel.grid(True, which="both", alpha=0.3)
        panel.legend(fontsize=7)
        panel.set_title(ptitle)
    per_n: dict[int, list[float]] = {}
    for r in rows:
        if r.get("kib_per_env") is not None and r["num_envs"] >= 16:
            per_n.setdefault(r["num_envs"], []).append(r["kib_per_env"])
    if per_n:
        ns = sorted(per_n)
        mem.plot(ns, [max(per_n[n]) for n in ns], "o-", color="tab:green")
    mem.set_xscale("log", base=2)
    mem.set_xlabel("environments N")
    mem.set_ylabel("RSS growth per env, KiB")
    mem.set_ylim(bottom=0)
    mem.grid(True, which="both", alpha=0.3)
    mem.set_title("memory")
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 2:
        print("usage: python -m quadsmc.perf.scaling RUN.jsonl OUT.png", file=sys.stderr)
        return 2
    try:
        print(f"wrote {plot(load(Path(args[0])), Path(args[1]))}")
    except (OSError, ValueError, KeyError) as e:
        print(f"quadsmc.perf.scaling: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
