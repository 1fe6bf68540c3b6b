"""``summary.md`` and PNGs of a sweep folder: metrics against parameters over seeds, heatmaps, best points.

Statistics are over the seeds of each point and use the ``ok`` runs only (failed and timed-out
runs are counted, not averaged): the mean with the 95 % confidence interval of the mean,
``mean ± t(0.975, n-1) s / sqrt(n)`` (Student t, ``s`` the sample standard deviation over the
``n`` seeds), and the spread of the runs themselves, their 2.5 % and 97.5 % percentiles.
A point with one seed has neither.
"""

from __future__ import annotations

import json
import math
from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.sweep.errors import SweepError
from experiments.sweep.spec import RESERVED

__all__ = ["summarize", "point_statistics"]

_MAX_LINES = 8  # beyond this many combinations of the other parameters, a plot averages over them


def point_statistics(df: pd.DataFrame, parameters: list[str], metric: str) -> pd.DataFrame:
    """Per point: ``n`` ok seeds, ``failed``, ``mean``, ``std``, ``ci_low``, ``ci_high`` (of the mean),
    ``p2_5``, ``p97_5`` (of the runs) of ``metric``."""
    from scipy import stats

    keys = parameters or None
    groups = df.groupby(keys, sort=True, dropna=False) if keys else [((), df)]
    rows = []
    for key, g in groups:
        key = key if isinstance(key, tuple) else (key,)
        ok = g.loc[g["status"] == "ok", metric].astype(float)
        ok = ok[np.isfinite(ok)] if ok.notna().any() else ok.dropna()
        n = len(ok)
        mean = float(ok.mean()) if n else math.nan
        std = float(ok.std(ddof=1)) if n > 1 else math.nan
        half = float(stats.t.ppf(0.975, n - 1) * std / math.sqrt(n)) if n > 1 else math.nan
        lo, hi = (float(v) for v in np.percentile(ok, [2.5, 97.5])) if n > 1 else (math.nan, math.nan)
        rows.append({**dict(zip(parameters, key)), "n": n, "failed": int((g["status"] != "ok").sum()),
                     "mean": mean, "std": std, "ci_low": mean - half, "ci_high": mean + half, "p2_5": lo, "p97_5": hi})
    return pd.DataFrame(rows)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _numeric(series: pd.Series) -> bool:
    return pd.api.types.is_numeric_dtype(series) and not pd.api.types.is_bool_dtype(series)


def _levels(df: pd.DataFrame, p: str) -> list:
    """Values of a parameter: sorted numbers, else in the order of the sweep file (design order)."""
    return sorted(df[p].unique()) if _numeric(df[p]) else list(dict.fromkeys(df[p]))


def _figure(w: float, h: float):
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), layout="constrained")


def _line_plot(df: pd.DataFrame, params: list[str], metric: str, p: str, path: Path) -> None:
    others = [q for q in params if q != p]
    combos = df[others].drop_duplicates() if others else pd.DataFrame([{}])
    groups = [p, *others] if len(combos) <= _MAX_LINES else [p]
    st = point_statistics(df, groups, metric)
    fig = _figure(6.4, 4.0)
    ax = fig.subplots()
    numeric = _numeric(df[p])
    levels = None if numeric else _levels(df, p)
    for combo, g in (st.groupby(others, sort=True) if groups != [p] else [((), st)]):
        g = g.sort_values(p) if numeric else g.set_index(p).loc[[v for v in levels if v in set(g[p])]].reset_index()
        x = g[p].to_numpy(float) if numeric else np.array([levels.index(v) for v in g[p]])
        combo = combo if isinstance(combo, tuple) else (combo,)
        label = ", ".join(f"{q} = {_fmt(v)}" for q, v in zip(others, combo)) if groups != [p] else (
            "mean over the other parameters" if others else "mean")
        line, = ax.plot(x, g["mean"], marker="o", ms=3, label=label)
        ax.fill_between(x, g["ci_low"], g["ci_high"], alpha=0.2, color=line.get_color(), lw=0)
    if not numeric:
        ax.set_xticks(range(len(levels)), [str(v) for v in levels])
    ax.set_xlabel(p)
    ax.set_ylabel(metric)
    ax.set_title(f"{metric} against {p}: mean over seeds, 95 % CI", fontsize=9)
    ax.grid(True, alpha=0.3)
    if len(ax.lines) > 1:
        ax.legend(fontsize=7)
    fig.savefig(path, dpi=110)


def _pair_plot(df: pd.DataFrame, metric: str, a: str, b: str, grid: bool, path: Path, averaged: bool) -> None:
    fig = _figure(6.0, 4.6)
    ax = fig.subplots()
    st = point_statistics(df, [a, b], metric)
    if grid:
        table = st.pivot(index=b, columns=a, values="mean").reindex(index=_levels(df, b), columns=_levels(df, a))
        im = ax.imshow(table.to_numpy(float), origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(table.columns)), [_fmt(v) for v in table.columns], fontsize=7, rotation=45)
        ax.set_yticks(range(len(table.index)), [_fmt(v) for v in table.index], fontsize=7)
        for (i, j), v in np.ndenumerate(table.to_numpy(float)):
            ax.text(j, i, _fmt(float(v)), ha="center", va="center", fontsize=6, color="w")
    else:
        im = ax.scatter(st[a], st[b], c=st["mean"], cmap="viridis", s=25)
    over = "seeds and the other parameters" if averaged else "seeds"
    fig.colorbar(im, ax=ax, label=f"{metric} (mean over {over})")
    ax.set_xlabel(a)
    ax.set_ylabel(b)
    ax.set_title(f"{metric} over {a} and {b}", fontsize=9)
    fig.savefig(path, dpi=110)


def _histogram(df: pd.DataFrame, metric: str, path: Path) -> None:
    st = point_statistics(df, [], metric).iloc[0]
    values = df.loc[df["status"] == "ok", metric].astype(float)
    fig = _figure(6.0, 3.6)
    ax = fig.subplots()
    ax.hist(values[np.isfinite(values)], bins="auto", alpha=0.7)
    ax.axvline(st["mean"], color="k", lw=1.2, label=f"mean {_fmt(st['mean'])}")
    ax.axvspan(st["ci_low"], st["ci_high"], color="k", alpha=0.2, label="95 % CI of the mean")
    for q in ("p2_5", "p97_5"):
        ax.axvline(st[q], color="C3", lw=1.0, ls="--", label="2.5 / 97.5 % of runs" if q == "p2_5" else None)
    ax.set_xlabel(metric)
    ax.set_ylabel("runs")
    ax.set_title(f"{metric} over {int(st['n'])} seeds", fontsize=9)
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=110)


def summarize(out: str | Path, *, best: int = 5) -> Path:
    """Write ``summary.md`` and PNGs into a sweep folder; return the path of ``summary.md``.

    Parameters
    ----------
    out : path
        A folder written by :func:`~experiments.sweep.run_sweep` (``runs.parquet``, ``sweep.json``).
    best : int
        How many best points to list per metric (lowest mean first).
    """
    out = Path(out)
    if not (out / "runs.parquet").is_file() or not (out / "sweep.json").is_file():
        raise SweepError(f"{out} is not a sweep folder (no runs.parquet and sweep.json); run the sweep first")
    meta = json.loads((out / "sweep.json").read_text())
    df = pd.read_parquet(out / "runs.parquet")
    params = [p for p in meta["parameters"] if p in df.columns]
    metrics = [c for c in df.columns if c not in {*params, *RESERVED}]
    counts = df["status"].value_counts().to_dict()
    what = f"scenario `{meta['scenario']}`" if meta.get("scenario") else f"study function `{meta['run']}`"
    lines = [f"# Sweep {meta['name']}", "", meta.get("title") or "", "",
             f"{what}; {meta['method']} design, {len(params)} parameter(s), {len(meta['seeds'])} seed(s) per point; "
             f"{len(df)} of {meta['runs']} runs recorded: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) + ".",
             "", "Statistics over the seeds of each point, `ok` runs only: mean and the 95 % confidence interval "
             "of the mean (Student t).", ""]
    ok_wall = df.loc[df["status"] == "ok", "wall_s"]
    if len(ok_wall):
        lines += [f"Run wall time: median {ok_wall.median():.3g} s (min {ok_wall.min():.3g}, max {ok_wall.max():.3g}).", ""]
    failed = df[df["status"] != "ok"]
    if len(failed):
        lines += ["## Failed runs", "", "| " + " | ".join([*params, "seed", "status", "error"]) + " |",
                  "|" + "---|" * (len(params) + 3)]
        for _, r in failed.head(20).iterrows():
            lines.append("| " + " | ".join([*(_fmt(r[p]) for p in params), str(r["seed"]), r["status"],
                                            str(r["error"]).replace("|", "/")[:200]]) + " |")
        if len(failed) > 20:
            lines.append(f"\n… and {len(failed) - 20} more (see runs.parquet).")
        lines.append("")
    grid = meta["method"] == "grid"
    for m in metrics:
        st = point_statistics(df, params, m)
        head = f"Best {min(best, len(st))} point(s), lowest mean first:" if params else "Over the seeds:"
        lines += [f"## {m}", "", head, "",
                  "| " + " | ".join([*params, "n", "mean", "95 % CI of the mean", "2.5–97.5 % of runs", "std"]) + " |",
                  "|" + "---|" * (len(params) + 5)]
        for _, r in st.sort_values("mean", na_position="last").head(best).iterrows():
            ci = f"[{_fmt(r['ci_low'])}, {_fmt(r['ci_high'])}]" if r["n"] > 1 else "–"
            spread = f"[{_fmt(r['p2_5'])}, {_fmt(r['p97_5'])}]" if r["n"] > 1 else "–"
            lines.append("| " + " | ".join([*(_fmt(r[p]) for p in params), str(int(r["n"])), _fmt(r["mean"]), ci,
                                            spread, _fmt(r["std"])]) + " |")
        lines.append("")
        if not params:
            png = f"{m}__histogram.png"
            _histogram(df, m, out / png)
            lines.append(f"![{m} over the seeds]({png})")
        for p in params:
            png = f"{m}__{p}.png"
            _line_plot(df, params, m, p, out / png)
            lines.append(f"![{m} against {p}]({png})")
        for a, b in combinations(params, 2):
            png = f"{m}__{a}__{b}.png"
            _pair_plot(df, m, a, b, grid, out / png, averaged=len(params) > 2)
            lines.append(f"![{m} over {a} and {b}]({png})")
        lines.append("")
    path = out / "summary.md"
    path.write_text("\n".join(lines))
    return path
