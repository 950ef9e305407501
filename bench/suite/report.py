"""The benchmark suite's plots, REPORT.md and --compare (bench/suite/run.py writes the figures)."""
import json
from pathlib import Path


def _mb(b):
    return b / 2**20


def _setting(s):
    return ", ".join(f"{k}={v}" for k, v in s.items())


def plots(out, r):
    """PNG plots beside results.json; returns their names (empty without matplotlib)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    made = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        made.append(name)

    # Error against time per scene: every setting, the Pareto front joined, peers as stars.
    scenes = sorted({e["scene"] for e in r["error_vs_time"]})
    for scene in scenes:
        rows = [e for e in r["error_vs_time"] if e["scene"] == scene and e["rel_l2"] > 0]
        if not rows:
            continue
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        for backend, marker in (("cpu", "o"), ("gl", "s")):
            pts = [e for e in rows if e["setting"].get("backend") == backend]
            if pts:
                ax.scatter([e["seconds"] for e in pts], [e["rel_l2"] for e in pts], marker=marker,
                           label=f"sphstream {backend}")
                for e in pts:
                    label = ",".join(str(v) for k, v in e["setting"].items() if k != "backend")
                    ax.annotate(label, (e["seconds"], e["rel_l2"]), fontsize=7,
                                xytext=(3, 3), textcoords="offset points")
        front = sorted((e for e in rows if e["pareto"]), key=lambda e: e["seconds"])
        if front:
            ax.plot([e["seconds"] for e in front], [e["rel_l2"] for e in front], "k--", lw=0.8,
                    label="Pareto front")
        exact = [e for e in r["error_vs_time"] if e["scene"] == scene and e["rel_l2"] == 0]
        for e in exact:
            ax.axvline(e["seconds"], color="grey", lw=0.8, ls=":",
                       label="exact reference (error 0)")
        if rows[0]["mode"] == "column":
            for p in r.get("peers", []):
                if p.get("rel_l2_vs_exact"):
                    ax.scatter([p["seconds"]], [p["rel_l2_vs_exact"]], marker="*", s=120,
                               label=f"{p['tool']} {p['version']}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("whole command, s")
        ax.set_ylabel("rel. L2 against the exact image")
        ax.set_title(scene)
        ax.legend(fontsize=8)
        save(fig, f"error_vs_time-{scene}.png")

    # Throughput and peak RSS against N.
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for stage in sorted({t["stage"] for t in r["throughput"]}):
        pts = sorted((t for t in r["throughput"] if t["stage"] == stage), key=lambda t: t["particles"])
        a1.plot([t["particles"] for t in pts], [t["particles_per_second"] for t in pts], "o-",
                label=stage)
    for stage in sorted({m["stage"] for m in r["memory"]}):
        pts = sorted((m for m in r["memory"] if m["stage"] == stage), key=lambda m: m["particles"])
        a2.plot([m["particles"] for m in pts], [_mb(m["peak_rss_bytes"]) for m in pts], "o-",
                label=stage)
    for ax, label in ((a1, "particles / s"), (a2, "peak RSS, MiB")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("particles")
        ax.set_ylabel(label)
        ax.legend(fontsize=7)
    save(fig, "throughput_memory.png")

    # Frame time against N at one view (flat once the cut saturates), and the fly-through.
    still = sorted((f for f in r["frames"] if "frame_ms" not in f), key=lambda f: f["particles"])
    if still:
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        for backend in sorted({f["backend"] for f in still}):
            pts = [f for f in still if f["backend"] == backend]
            ax.plot([f["particles"] for f in pts], [f["median_ms"] for f in pts], "o-",
                    label=f"{backend}, median frame")
            ax.plot([f["particles"] for f in pts], [f["p95_ms"] for f in pts], "x--",
                    label=f"{backend}, p95")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("particles in the store")
        ax.set_ylabel("frame time, ms")
        ax.set_title(f"one view (λ = 1), {still[0]['resolution'][0]}²")
        ax.legend()
        save(fig, "frame_time_vs_n.png")
    flights = [f for f in r["frames"] if "frame_ms" in f]
    if flights:
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        for f in flights:
            cache = ", GPU node cache" if "gpu-cache" in f.get("view", "") else ""
            ax.plot(f["frame_ms"], ".-", label=f"{f['backend']}{cache}, {f['particles']} particles")
        ax.set_xlabel("frame")
        ax.set_ylabel("frame time, ms")
        ax.set_yscale("log")
        ax.set_title("fly-through")
        ax.legend()
        save(fig, "fly_through.png")
    return made


def write_report(out, r):
    out = Path(out)
    images = plots(out, r)
    m = r["machine"]
    L = [f"# sphstream benchmark report ({r['profile']})", "",
         f"`{r['command']}`, {r['wall_seconds']:.0f} s, commit {m['commit']}, {m['date']}.", "",
         f"Machine: {m['cpu']}, {m['cores']} cores, {_mb(m['memory_bytes']) / 1024:.0f} GiB; "
         f"GL: {m['gl_renderer']}; `--backend auto` chose {m['backend_auto']} "
         f"({m['backend_auto_device']}); {m['compiler']}.", ""]
    for name in images:
        L += [f"![{name}]({name})", ""]
    L += ["## Error against run time", "",
          "| scene | setting | whole s | render s | rel. L2 | max error | pareto |",
          "|---|---|---|---|---|---|---|"]
    for e in r["error_vs_time"]:
        L.append(f"| {e['scene']} | {_setting(e['setting'])} | {e['seconds']:.3f} | "
                 f"{e.get('render_seconds', float('nan')):.3f} | {e['rel_l2']:.3g} | "
                 f"{e['max_error']:.3g} | {'*' if e['pareto'] else ''} |")
    if r["peers"]:
        L += ["", "## Peers", "", "| tool | version | setting | s | rel. L2 vs exact | "
              "rel. L2 vs analytic |", "|---|---|---|---|---|---|"]
        for p in r["peers"]:
            ex = p["rel_l2_vs_exact"]
            an = p["rel_l2_vs_analytic"]
            L.append(f"| {p['tool']} | {p['version']} | {p['setting']} | {p['seconds']:.3f} | "
                     f"{'—' if ex is None else f'{ex:.3g}'} | "
                     f"{'—' if an is None else f'{an:.3g}'} |")
    L += ["", "## Throughput", "", "| stage | particles | s | particles/s | MB/s |",
          "|---|---|---|---|---|"]
    for t in r["throughput"]:
        L.append(f"| {t['stage']} | {t['particles']} | {t['seconds']:.3f} | "
                 f"{t['particles_per_second']:.3g} | {t['mb_per_second']:.1f} |")
    L += ["", "## Memory", "", "| stage | particles | peak RSS MiB | GPU MiB | budget MiB |",
          "|---|---|---|---|---|"]
    for x in r["memory"]:
        L.append(f"| {x['stage']} | {x['particles']} | {_mb(x['peak_rss_bytes']):.0f} | "
                 f"{_mb(x['gpu_bytes']):.1f} | {_mb(x['budget_bytes']):.0f} |")
    L += ["", "## Frames", "", "| view | backend | particles | size | median ms | p95 ms | "
          "first ms | MB read / frame | MB uploaded / frame |", "|---|---|---|---|---|---|---|---|---|"]
    for f in r["frames"]:
        L.append(f"| {f['view']} | {f['backend']} | {f['particles']} | {f['resolution'][0]}² | "
                 f"{f['median_ms']:.1f} | {f['p95_ms']:.1f} | {f['first_ms']:.1f} | "
                 f"{_mb(f['bytes_read_per_frame']):.2f} | {_mb(f['bytes_uploaded_per_frame']):.2f} |")
    if r["notes"]:
        L += ["", "## Notes", ""] + [f"- {n}" for n in r["notes"]]
    tmp = out / "REPORT.md.tmp"
    tmp.write_text("\n".join(L) + "\n")
    tmp.rename(out / "REPORT.md")


def _figures(r):
    """Every comparable figure of a results.json, by a key that names it across runs."""
    f = {}
    for t in r.get("throughput", []):
        f[f"throughput {t['stage']} N={t['particles']}: s"] = t["seconds"]
    for m in r.get("memory", []):
        f[f"memory {m['stage']} N={m['particles']}: peak RSS"] = m["peak_rss_bytes"]
    for x in r.get("frames", []):
        k = f"frames {x['view']} {x['backend']} N={x['particles']} {x['resolution'][0]}²"
        f[k + ": median ms"] = x["median_ms"]
        f[k + ": p95 ms"] = x["p95_ms"]
    for e in r.get("error_vs_time", []):
        k = f"error_vs_time {e['scene']} {json.dumps(e['setting'], sort_keys=True)}"
        f[k + ": s"] = e["seconds"]
        if e["rel_l2"] > 0:
            f[k + ": rel. L2"] = e["rel_l2"]
    for p in r.get("peers", []):
        f[f"peers {p['tool']} {p['setting']}: s"] = p["seconds"]
    return f


def compare_text(old, new):
    """new / old per figure both runs hold (< 1: fewer seconds, bytes or error than before)."""
    a, b = _figures(old), _figures(new)
    common = [k for k in b if k in a and a[k]]
    lines = [f"# new / old: {new.get('machine', {}).get('commit', '?')} against "
             f"{old.get('machine', {}).get('commit', '?')} ({len(common)} figures in both; "
             f"{len(b) - len(common)} only in the new run, {len(a) - len(common)} only in the old)"]
    width = max((len(k) for k in common), default=10)
    for k in common:
        lines.append(f"{k:<{width}}  {a[k]:>12.4g} -> {b[k]:>12.4g}   x{b[k] / a[k]:.3f}")
    return "\n".join(lines)
