#!/usr/bin/python3
"""sphstream's benchmark suite: one command, one report.

    bench/run.sh -o DIR [--quick] [--sizes 1e6,1e7,1e8] [--peers] [--gpu] [--compare OLD.json]
    bench/run.sh --compare OLD/results.json NEW/results.json     (ratios only, nothing is run)

Generates its data (`sphstream generate`, kept in --data between runs), preprocesses it into LOD
stores, renders, flies and compares, and writes DIR/results.json (bench/suite/results.schema.json),
the plots beside it and DIR/REPORT.md. Every time is a wall time measured here around one
command (the median of --repeat runs where stated), every error a rel. L2 / max error of a float
image against the exact double-precision reference of the same frame (`sphstream compare`).

Profiles: --quick (default sizes 1e5,1e6; ends within 10 minutes on a 2-core machine without a
GPU) and the full run (1e6,1e7,1e8; within 2 hours there). 1e9 is accepted only with --sizes
and says how much disk it needs first. --gpu adds the GL backend's rows at full size (on a
machine with a hardware GPU; on llvmpipe GL runs only on the small error scenes).
"""
import argparse
import json
import math
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))
import report  # noqa: E402  (bench/suite/report.py: plots, REPORT.md, --compare)
sys.path.insert(0, str(ROOT / "bench"))
from pfm_image import read_pfm  # noqa: E402  (bench/pfm_image.py, shared with the peers' scripts)

SCHEMA_VERSION = 1
# Bytes on disk per particle: the generated HDF5 snapshot (positions, h, mass, density and
# InternalEnergy in float32, ~28 B) plus its store (~18 B at the default settings).
DISK_BYTES_PER_PARTICLE = 50


def parse_size(text):
    value = float(text)
    if not (value >= 1 and value == int(value)):
        raise argparse.ArgumentTypeError(f"--sizes: {text} is not a whole number of particles")
    return int(value)


class Bench:
    def __init__(self, args):
        self.args = args
        self.out = Path(args.output).resolve()
        self.data = Path(args.data).resolve()
        self.bin = str(Path(args.build, "sphstream").resolve())
        # The analytic answer is the suite's, not the build's under test: this tree's tool first
        # (an older build's may take one image per call).
        self.plummer_error = next((str(p) for p in (ROOT / "build" / "bench" / "plummer_error",
                                                    Path(args.build, "bench", "plummer_error"))
                                   if p.exists()), "")
        self.logs = self.out / "logs"
        self.work = self.out / "work"
        for d in (self.out, self.data, self.logs, self.work):
            d.mkdir(parents=True, exist_ok=True)
        self.results = {"schema_version": SCHEMA_VERSION, "profile": "quick" if args.quick else
                        "full", "throughput": [], "memory": [], "frames": [], "error_vs_time": [],
                        "peers": [], "notes": []}
        self.gl_info = None

    # One command: wall seconds and the child's peak RSS (os.wait4 gives that child's own).
    def run(self, cmd, tag, cwd=None, env=None):
        # The outputs a command names are removed first: no --force needed (older builds have
        # none), and nothing of an earlier run passes for this one's. They all lie in DIR/work.
        for flag, value in zip(cmd, cmd[1:]):
            if flag in ("-o", "--raw", "--stats") and str(value).startswith(str(self.work)):
                for old in Path(value).parent.glob(re.sub(r"%0?\d*d", "*", Path(value).name)):
                    old.unlink()
        log = self.logs / f"{tag}.log"
        with open(log, "w") as f:
            t0 = time.perf_counter()
            p = subprocess.Popen([str(c) for c in cmd], stdout=f, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, cwd=cwd, env=env)
            _, status, usage = os.wait4(p.pid, 0)
            wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        if p.returncode != 0:
            tail = log.read_text(errors="replace").strip().splitlines()[-3:]
            raise RuntimeError(f"{tag} failed ({p.returncode}): {' '.join(map(str, cmd))}\n  " +
                               "\n  ".join(tail))
        return wall, usage.ru_maxrss * 1024

    def timed(self, cmd, tag, repeat):
        runs = [self.run(cmd, tag) for _ in range(repeat)]
        return statistics.median(w for w, _ in runs), max(r for _, r in runs)

    def compare(self, image, exact):
        out = subprocess.run([self.bin, "compare", str(image), str(exact), "--json"],
                             check=True, capture_output=True, text=True).stdout
        d = json.loads(out)
        return d["rel_l2"], d["max_abs"]

    def analytic(self, args):
        if not self.plummer_error:
            return None
        out = subprocess.run([self.plummer_error] + args, capture_output=True, text=True).stdout
        m = re.search(r"rel_l2_vs_analytic\s+(\S+)", out)
        return float(m.group(1)) if m else None

    def skipped(self, what, error):
        """A row this build cannot produce (an older commit, no GL): noted, not fatal."""
        lines = [x.strip() for x in str(error).splitlines()[1:] if x.strip()]
        reason = next((x for x in lines if not x.startswith("Run with --help")), "failed")
        self.results["notes"].append(f"skipped {what}: {reason}")
        self.log(f"skipped {what}: {reason}")

    def analytic_many(self, images, args):
        """{image path: rel. L2 against the analytic Plummer column} for images of one size."""
        if not self.plummer_error:
            return {}
        cmd = [self.plummer_error] + [x for i in images for x in ("--npy", str(i))] + args
        out = subprocess.run(cmd, capture_output=True, text=True).stdout
        found = dict((f, float(e)) for e, f in re.findall(r"rel_l2_vs_analytic\s+(\S+)\s+(\S+)", out))
        if len(images) == 1:
            m = re.search(r"rel_l2_vs_analytic\s+(\S+)", out)
            found = {str(images[0]): float(m.group(1))} if m else {}
        return found

    def log(self, text):
        print(f"bench: {text}", flush=True)

    # --- data ---------------------------------------------------------------------------------
    def plummer(self, n):
        """The n-particle Plummer sphere (seed 1): one file with kNN smoothing lengths up to the
        error scenes' 4·10⁶; above, `--smoothing analytic` streamed into 4 files (16 from 10⁸),
        as bench/preprocess_scale.sh makes them. Returns the list of files."""
        big = n > 4_000_000
        files = 1 if not big else (16 if n >= 100_000_000 else 4)
        base = self.data / f"plummer-{n}.hdf5"
        paths = [base] if files == 1 else [self.data / f"plummer-{n}.{k}.hdf5"
                                           for k in range(files)]
        if not all(p.exists() for p in paths):
            self.log(f"generating a {n}-particle Plummer sphere")
            tmp = self.data / f"tmp-plummer-{n}.hdf5"
            cmd = [self.bin, "generate", "plummer", "--n", n, "--seed", 1, "-o", tmp]
            if big:
                cmd += ["--smoothing", "analytic", "--files", files]
            self.run(cmd, f"generate-{n}")
            made = [tmp] if files == 1 else [self.data / f"tmp-plummer-{n}.{k}.hdf5"
                                             for k in range(files)]
            for m, p in zip(made, paths):
                m.rename(p)
        return paths

    def store(self, n):
        """Preprocesses the n-particle snapshot (throughput and memory rows); returns the store."""
        snap = self.plummer(n)
        path = self.work / f"plummer-{n}.store"
        budget = self.args.memory
        wall, rss = self.run([self.bin, "preprocess", *snap, "-o", path, "--memory", budget],
                             f"preprocess-{n}")
        in_bytes = sum(p.stat().st_size for p in snap)
        self.results["throughput"].append({
            "stage": "preprocess", "particles": n, "seconds": wall, "particles_per_second": n / wall,
            "mb_per_second": in_bytes / 1e6 / wall, "input_bytes": in_bytes,
            "output_bytes": path.stat().st_size})
        self.results["memory"].append({"stage": "preprocess", "particles": n,
                                       "peak_rss_bytes": rss, "gpu_bytes": 0,
                                       "budget_bytes": parse_budget(budget)})
        return path

    # --- error against run time ---------------------------------------------------------------
    def error_scene(self, scene, mode, snap, cam, settings, exact_args, repeat, extra=None):
        """Renders `snap` once exactly (the reference) and at every setting; one row each."""
        extra = extra or []
        exact = self.work / f"{scene}-exact.npy"
        exact_stats = self.work / f"{scene}-exact.json"
        try:
            wall, rss = self.run([self.bin, "render", *snap, *cam, "--mode", mode, *extra,
                                  *exact_args, "--raw", exact, "--stats", exact_stats],
                                 f"{scene}-exact")
        except RuntimeError as e:
            self.skipped(f"scene {scene} (its exact image)", e)
            return
        rows = [{"scene": scene, "mode": mode, "setting": {"backend": "reference", "exact": True},
                 "seconds": wall, "render_seconds": json.load(open(exact_stats))[
                     "stage_seconds"]["total"], "rel_l2": 0.0, "max_error": 0.0,
                 "peak_rss_bytes": rss}]
        for setting in settings:
            tag = f"{scene}-" + "-".join(f"{k}{v}" for k, v in setting.items())
            flags = []
            for k, v in setting.items():
                flags += [f"--{k.replace('_', '-')}", str(v)]
            npy, stats = self.work / f"{tag}.npy", self.work / f"{tag}.json"
            reps = 1 if setting.get("backend") == "gl" and not self.args.gpu else repeat
            try:
                wall, rss = self.timed([self.bin, "render", *snap, *cam, "--mode", mode,
                                        *extra, *flags, "--raw", npy, "--stats", stats], tag,
                                       reps)
            except RuntimeError as e:  # e.g. an older build without this backend or option
                self.skipped(f"{scene} {setting}", e)
                continue
            st = json.load(open(stats))
            if st.get("backend") == "gl" and self.gl_info is None:
                self.gl_info = st.get("device")
            rel, mx = self.compare(npy, exact)
            row = {"scene": scene, "mode": mode, "setting": setting, "seconds": wall,
                   "render_seconds": st["stage_seconds"]["total"], "rel_l2": rel,
                   "max_error": mx, "peak_rss_bytes": rss}
            row["image"] = npy
            rows.append(row)
        if mode == "column" and scene.startswith("plummer"):
            # One call for the scene: the analytic image is computed once (plummer_error).
            images = [exact] + [r["image"] for r in rows[1:]]
            errors = self.analytic_many(images, ["--fov", "40", "--distance", "6"])
            for r, image in zip(rows, images):
                r["rel_l2_vs_analytic"] = errors.get(str(image))
        for r in rows:
            r.pop("image", None)
        mark_pareto(rows)
        self.results["error_vs_time"] += rows

    def error_vs_time(self):
        """The scenes of issue #8 and of bench/volume_cpu.sh: a Plummer sphere's column density
        at 1024² (10⁶ particles, 4·10⁶ in the full run), its dvr, and the dam break's iso and dvr
        close-up at 640x360, each at the cpu backend's level-of-detail settings and GL's."""
        quick, gl = self.args.quick, not self.args.no_gl
        n = self.column_n()
        cam = ["--width", 1024, "--height", 1024, "--eye", "0,0,6", "--look-at", "0,0,0",
               "--fov", 40]
        radii = [2, 4, 8, 16, 0] if quick else [2, 4, 6, 8, 12, 16, 32, 0]
        settings = [{"backend": "cpu", "splat_max_radius": r} for r in radii]
        if gl:
            settings += [{"backend": "gl", "splat_max_radius": r} for r in (16, 8)]
        self.log(f"error against time: column, {n} particles, 1024²")
        self.error_scene(f"plummer-{n}-column", "column", self.plummer(n), cam, settings,
                         ["--backend", "reference"], self.args.repeat)

        cells = [0.35, 0.75, 1.5, 3.0]
        volume = [{"backend": "cpu", "grid_cell": c} for c in cells]
        if gl:
            volume += [{"backend": "gl", "grid_cell": c} for c in (0.75, 1.5)]
        exact = ["--backend", "reference", "--grid", "full"]
        nv = self.args.error_n or (20000 if quick else 100000)
        wv = 256 if quick else 384
        cam = ["--width", wv, "--height", wv, "--eye", "0,3,11", "--look-at", "0,0,0", "--fov", 50]
        self.log(f"error against time: dvr, {nv} particles, {wv}²")
        self.error_scene(f"plummer-{nv}-dvr", "dvr", self.plummer(nv), cam, volume, exact,
                         self.args.repeat, ["--log"])

        water = self.dambreak()
        cam = ["--width", 640, "--height", 360, "--eye", "3.5,2.5,6.5", "--look-at",
               "0.5,1,0.26", "--fov", 30]
        for mode, extra in (("iso", ["--iso", 500]), ("dvr", [])):
            self.log(f"error against time: dam break {mode}, 640x360")
            self.error_scene(f"dambreak-{mode}", mode, water, cam, volume, exact,
                             self.args.repeat, extra)

    def column_n(self):
        return self.args.error_n or (1000000 if self.args.quick else 4000000)

    def dambreak(self):
        path = self.data / "dambreak.hdf5"
        if not path.exists():
            tmp = self.data / "tmp-dambreak.hdf5"
            self.run([self.bin, "generate", "dambreak", "-o", tmp], "generate-dambreak")
            tmp.rename(path)
        return [path]

    # --- frames: one view per size, and a fly-through -----------------------------------------
    def frame_rows(self, stores):
        # One view, held for 4 frames: the first loads the cut, the others are the still frame.
        w = 512
        still = self.work / "still.json"
        still.write_text(json.dumps({"keyframes": [
            {"time": 0, "eye": [0, 2, 12], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 50},
            {"time": 1, "eye": [0, 2, 12]}]}))
        # GL on llvmpipe would take minutes per frame of the large stores: with --gpu only.
        backends = ["cpu", "gl"] if (self.args.gpu and not self.args.no_gl) else ["cpu"]
        for backend in backends:
            for n, store in stores:
                tag = f"frame-{backend}-{n}"
                stats = self.work / f"{tag}.json"
                try:
                    _, rss = self.run([self.bin, "fly", store, "--path", still, "--frames", 4,
                                       "--width", w, "--height", w, "--backend", backend,
                                       "--stats", stats, "-o", self.work / f"{tag}-%02d.png"],
                                      tag)
                except RuntimeError as e:
                    self.skipped(f"{backend} frames of the {n}-particle store", e)
                    continue
                self.add_frames(stats, "column", backend, n, w, "one view, 4 frames", rss)
        n, store = stores[-1]
        frames = 12 if self.args.quick else 48
        # GL flies with and without its GPU node cache (the nodes of the cut kept on the GPU).
        flights = [(b, []) for b in backends]
        if "gl" in backends:
            flights.append(("gl", ["--gpu-cache", "4G"]))
        for backend, extra in flights:
            tag = f"fly-{backend}-{n}" + ("-gpu-cache" if extra else "")
            stats = self.work / f"{tag}.json"
            try:
                _, rss = self.run([self.bin, "fly", store, "--orbit", "--frames", frames,
                                   "--orbit-radius", 6, "--look-at", "0,0,0", "--fov", 50,
                                   "--width", 256, "--height", 256, "--backend", backend, *extra,
                                   "--stats", stats, "-o", self.work / f"{tag}-%02d.png"],
                                  tag)
            except RuntimeError as e:
                self.skipped(f"the {backend} fly-through", e)
                continue
            what = f"fly-through, {frames} frames" + (", --gpu-cache 4G" if extra else "")
            self.add_frames(stats, "column", backend, n, 256, what, rss, keep_series=True)

    def add_frames(self, stats_path, mode, backend, n, w, what, rss, keep_series=False):
        d = json.load(open(stats_path))
        fr = d["frames"]
        secs = [f["frame_seconds"] for f in fr]
        # The first frame pays for loading the cut; the figures of a still view are the others'.
        later = secs[1:] or secs
        pager = d["summary"].get("pager", {})
        row = {"mode": mode, "backend": backend, "particles": n, "resolution": [w, w],
               "view": what, "frames": len(fr), "median_ms": 1e3 * statistics.median(later),
               "p95_ms": 1e3 * percentile(later, 95), "first_ms": 1e3 * secs[0],
               "bytes_read_per_frame": pager.get("bytes_decoded", 0) / len(fr),
               "bytes_uploaded_per_frame": statistics.median(
                   f.get("extra", {}).get("uploaded_bytes", 0) for f in (fr[1:] or fr)),
               "particles_per_frame": statistics.median(f["particles_read"] for f in fr),
               "peak_rss_bytes": rss, "device": fr[0].get("device", "")}
        if keep_series:
            row["frame_ms"] = [1e3 * s for s in secs]
        self.results["frames"].append(row)
        self.results["memory"].append({"stage": f"fly ({backend}, {what})", "particles": n,
                                       "peak_rss_bytes": rss,
                                       "gpu_bytes": max(f.get("gpu_bytes", 0) for f in fr),
                                       "budget_bytes": fr[0].get("lod", {}).get(
                                           "memory_budget_bytes", 0)})

    def render_throughput(self, sizes):
        w = 1024
        cam = ["--width", w, "--height", w, "--eye", "0,0,6", "--look-at", "0,0,0", "--fov", 40]
        for n in sizes:
            if n > 10_000_000:  # whole snapshots in core: 10⁸ would need ~13 GB; stores above
                continue
            snap = self.plummer(n)
            stats = self.work / f"render-{n}.json"
            try:
                wall, rss = self.timed([self.bin, "render", *snap, *cam, "--backend", "cpu",
                                        "--stats", stats, "-o", self.work / f"render-{n}.png"],
                                       f"render-{n}",
                                       self.args.repeat if n <= 10**6 else 1)
            except RuntimeError as e:
                self.skipped(f"the cpu render of {n} particles", e)
                continue
            st = json.load(open(stats))
            self.results["throughput"].append({
                "stage": "render column cpu (whole command, snapshot)", "particles": n,
                "seconds": wall, "particles_per_second": n / wall,
                "mb_per_second": sum(p.stat().st_size for p in snap) / 1e6 / wall,
                "render_seconds": st["stage_seconds"]["total"]})
            self.results["memory"].append({"stage": "render column cpu (snapshot)",
                                           "particles": n, "peak_rss_bytes": rss,
                                           "gpu_bytes": st.get("gpu_bytes", 0),
                                           "budget_bytes": 0})

    # --- peers ---------------------------------------------------------------------------------
    def peers(self):
        """SPLASH and yt on the column scene's Plummer sphere, orthographic window |x|,|y| <=
        2.184 (what the perspective camera at distance 6 with a 40° field sees at z = 0), against
        the analytic profile and against the exact image of that orthographic window (the
        reference from 10⁵ units away with the field narrowed to the same window: the rays
        diverge by 4e-5 across the sphere)."""
        n, w, half = self.column_n(), 1024, 2.184
        snap = self.plummer(n)[0]
        far = 1e5
        fov = math.degrees(2 * math.atan(half / far))
        exact = self.work / f"peers-{n}-exact.npy"
        self.run([self.bin, "render", snap, "--width", w, "--height", w, "--eye", f"0,0,{far}",
                  "--look-at", "0,0,0", "--fov", fov, "--backend", "reference", "--raw", exact],
                 "peers-exact")
        floor = self.analytic(["--npy", str(exact), "--fov", str(fov), "--distance", str(far)])
        self.results["notes"].append(
            f"peers: the exact orthographic image (the reference from {far:g} away) itself "
            f"lies {floor:.2g} rel. L2 from the analytic profile: the {n} particles' sampling "
            "noise, the floor of every tool's error against the analytic profile"
            if floor is not None else "peers: plummer_error missing (build the benchmarks)")
        repeat = self.args.repeat
        if shutil.which("splash"):
            gadget = self.data / f"plummer-{n}.gadget"
            if not gadget.exists():
                self.run([self.bin, "generate", "plummer", "--n", n, "--seed", 1, "-o", gadget,
                          "--format", "gadget1"], "peers-gadget1")
            d = self.work / "splash"
            d.mkdir(exist_ok=True)
            limits = [f" {-half} {half}", f" {-half} {half}", " -3 3"] + [" 0 0"] * 7
            (d / "col.limits").write_text("\n".join(limits) + "\n")
            link = d / "plummer.gadget"
            if not link.exists():
                link.symlink_to(gadget)
            cmd = ["splash", "-p", "col", "-f", "gadget", "-x", 1, "-y", 2, "-r", 9,
                   f"--npix={w}", "-dev", "/png", "-o", "pfm", "plummer.gadget"]
            runs = [self.run_in(cmd, "peer-splash", d) for _ in range(repeat)]
            version = package_version("splash") or "installed"
            self.add_peer("SPLASH", version, "M4, exact line integral (default)",
                          statistics.median(runs), d / "plummer.gadget_columndensity_proj.pfm",
                          exact, half)
        else:
            self.results["notes"].append("peers: SPLASH missing (apt-get install splash)")
        py = "/usr/bin/python3"
        if subprocess.run([py, "-c", "import yt"], capture_output=True).returncode == 0:
            pfm = self.work / "yt.pfm"
            cmd = [py, ROOT / "bench" / "yt_column.py", snap, pfm, w, half]
            runs = [self.run(cmd, "peer-yt")[0] for _ in range(repeat)]
            version = subprocess.run([py, "-c", "import yt; print(yt.__version__)"],
                                     capture_output=True, text=True).stdout.strip()
            self.add_peer("yt", version, "cubic (M4) line integral, pixelize_sph_kernel_projection",
                          statistics.median(runs), pfm, exact, half)
        else:
            self.results["notes"].append("peers: yt missing (apt-get install python3-yt)")
        # py-sphviewer2 is no Debian package: bench/column_vs_sphviewer2.sh builds it from its
        # source into a virtual environment (--sphviewer2-venv, by default that script's).
        venv = Path(self.args.sphviewer2_venv or ROOT / "out" / "venv-sphviewer2")
        vpy = venv / "bin" / "python"
        if vpy.exists() and subprocess.run([vpy, "-c", "import sphviewer2"],
                                           capture_output=True).returncode == 0:
            version = subprocess.run(
                [vpy, "-c", "import importlib.metadata as m; print(m.version('py-sphviewer2'))"],
                capture_output=True, text=True).stdout.strip() + " (from source)"
            threads = os.cpu_count() or 1
            for png in (False, True):
                pfm = self.work / "sphviewer2.pfm"
                cmd = [vpy, ROOT / "bench" / "sphviewer2_column.py", snap, pfm, "--half-width",
                       half, "--cells-per-h", 4, "--threads", threads]
                if png:
                    cmd += ["--png", self.work / "sphviewer2.png"]
                runs = [self.run(cmd, "peer-sphviewer2")[0] for _ in range(repeat)]
                self.add_peer("py-sphviewer2", version,
                              f"4 cells per h, {threads} threads, "
                              + ("raw image and a matplotlib PNG" if png else "raw image"),
                              statistics.median(runs), pfm, exact, half)
        else:
            self.results["notes"].append(
                "peers: py-sphviewer2 missing (bench/column_vs_sphviewer2.sh builds it from source)")

    def run_in(self, cmd, tag, cwd):
        return self.run(cmd, tag, cwd=cwd)[0]

    def add_peer(self, tool, version, setting, seconds, pfm, exact, half):
        import numpy as np
        img = read_pfm(pfm)[::-1]  # PFM rows run bottom to top; .npy row 0 is the top
        ref = np.load(exact)
        row = {"tool": tool, "version": version, "setting": setting, "seconds": seconds,
               "rel_l2_vs_exact": None, "rel_l2_vs_analytic": self.analytic(
                   ["--pfm", str(pfm), "--half-width", str(half)])}
        if img.shape == ref.shape:
            row["rel_l2_vs_exact"] = float(np.sqrt(np.sum((img - ref) ** 2) / np.sum(ref ** 2)))
        self.results["peers"].append(row)

    # --- machine ---------------------------------------------------------------------------------
    def machine(self):
        cpu = ""
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
        mem = 0
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                mem = int(line.split()[1]) * 1024
        cache = Path(self.args.build, "CMakeCache.txt")
        compiler = ""
        if cache.exists():
            m = re.search(r"CMAKE_CXX_COMPILER:\w+=(.*)", cache.read_text())
            if m:
                compiler = first_line([m.group(1), "--version"]) or m.group(1)
        # The commit of the build under test (its CMake source tree), not the suite's.
        source = ROOT
        if cache.exists():
            m = re.search(r"CMAKE_HOME_DIRECTORY:INTERNAL=(.*)", cache.read_text())
            if m:
                source = Path(m.group(1).strip())
        commit = subprocess.run(["git", "-C", source, "rev-parse", "--short=12", "HEAD"],
                                capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", source, "status", "--porcelain", "-uno"],
                               capture_output=True, text=True).stdout.strip()
        # The backend `auto` picks, and GL's renderer string, from one small frame.
        probe = self.work / "probe.json"
        small = self.plummer(min(self.sizes))
        self.run([self.bin, "render", *small, "--width", 64, "--height", 64,
                  "--stats", probe, "-o", self.work / "probe.png"], "probe")
        auto = json.load(open(probe))
        gl = self.gl_info
        if gl is None and not self.args.no_gl:
            try:
                self.run([self.bin, "render", *small, "--width", 64,
                          "--height", 64, "--backend", "gl", "--stats", probe, "-o",
                          self.work / "probe.png"], "probe-gl")
                gl = json.load(open(probe)).get("device")
            except RuntimeError as e:
                gl = f"unavailable: {str(e).splitlines()[-1].strip()}"
        return {"cpu": cpu, "cores": os.cpu_count(), "memory_bytes": mem,
                "gl_renderer": gl or "not probed (--no-gl)", "backend_auto": auto.get("backend"),
                "backend_auto_device": auto.get("device"), "compiler": compiler,
                "commit": commit + ("-dirty" if dirty else ""), "date": time.strftime(
                    "%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "kernel": platform.release(),
                "python": platform.python_version()}

    def go(self):
        a = self.args
        self.sizes = a.sizes or ([100000, 1000000] if a.quick else [1000000, 10000000, 100000000])
        need = sum(self.sizes) * DISK_BYTES_PER_PARTICLE
        free = shutil.disk_usage(self.data).free
        if max(self.sizes) >= 10**9 or need > free:
            self.log(f"these sizes need about {need / 1e9:.0f} GB of disk "
                     f"({free / 1e9:.0f} GB free under {self.data})")
            if need > free:
                sys.exit("bench: not enough disk for --sizes; free some or use --data elsewhere")
        t0 = time.perf_counter()
        stores = []
        for n in self.sizes:
            self.log(f"preprocessing {n} particles")
            stores.append((n, self.store(n)))
        self.log("frames from the stores")
        self.frame_rows(stores)
        self.log("render throughput")
        self.render_throughput(self.sizes)
        self.error_vs_time()
        if a.peers:
            self.log("peers")
            self.peers()
        self.results["machine"] = self.machine()
        self.results["wall_seconds"] = time.perf_counter() - t0
        self.results["command"] = " ".join(["bench/run.sh"] + sys.argv[1:])
        path = self.out / "results.json"
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(self.results, indent=1) + "\n")
        tmp.rename(path)
        self.log(f"wrote {path} ({self.results['wall_seconds']:.0f} s)")
        report.write_report(self.out, self.results)
        self.log(f"wrote {self.out / 'REPORT.md'} and its plots")
        if a.compare:
            print(report.compare_text(json.load(open(a.compare)), self.results))


def parse_budget(text):
    m = re.fullmatch(r"(\d+(?:\.\d+)?)([KMGT]?)", text.strip().upper())
    if not m:
        return 0
    return int(float(m.group(1)) * 1024 ** " KMGT".index(m.group(2) or " "))


def percentile(values, q):
    v = sorted(values)
    k = (len(v) - 1) * q / 100.0
    lo, hi = math.floor(k), math.ceil(k)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def mark_pareto(rows):
    """A row is on the front when no other row of its scene is both faster and more accurate."""
    for r in rows:
        r["pareto"] = not any(o is not r and o["seconds"] <= r["seconds"] and
                              o["rel_l2"] <= r["rel_l2"] and
                              (o["seconds"] < r["seconds"] or o["rel_l2"] < r["rel_l2"])
                              for o in rows)


def package_version(name):
    out = subprocess.run(["dpkg-query", "-W", "-f", "${Version}", name], capture_output=True,
                         text=True)
    return out.stdout.strip() if out.returncode == 0 else ""


def first_line(cmd):
    try:
        out = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.TimeoutExpired):
        return ""
    for line in (out.stdout + out.stderr).splitlines():
        if line.strip():
            return line.strip()
    return ""


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", help="directory for results.json, the plots and REPORT.md")
    p.add_argument("--quick", action="store_true", help="the 10-minute profile")
    p.add_argument("--sizes", type=lambda s: [parse_size(x) for x in s.split(",")],
                   help="particle counts of the stores, e.g. 1e6,1e7,1e8")
    p.add_argument("--peers", action="store_true", help="also time SPLASH, yt and py-sphviewer2")
    p.add_argument("--sphviewer2-venv", help="virtual environment with py-sphviewer2 "
                   "(default out/venv-sphviewer2, which bench/column_vs_sphviewer2.sh builds)")
    p.add_argument("--gpu", action="store_true", help="GL rows at full size (a hardware GPU)")
    p.add_argument("--no-gl", action="store_true", help="no GL rows at all")
    p.add_argument("--compare", metavar="OLD.json", help="print ratios against an earlier run")
    p.add_argument("--repeat", type=int, default=3, help="runs per timed row (median)")
    p.add_argument("--error-n", type=parse_size, help="particles of the error scenes")
    p.add_argument("--memory", default="2G", help="preprocess --memory budget")
    p.add_argument("--build", default=str(ROOT / "build"), help="the build with sphstream")
    p.add_argument("--data", default=str(ROOT / "out" / "bench-data"),
                   help="where generated snapshots are kept between runs")
    p.add_argument("new", nargs="?", help="with --compare and no -o: the newer results.json")
    a = p.parse_args()
    if a.compare and not a.output:
        if not a.new:
            p.error("--compare OLD.json needs NEW.json, or -o DIR to run first")
        print(report.compare_text(json.load(open(a.compare)), json.load(open(a.new))))
        return
    if not a.output:
        p.error("-o DIR is required")
    if not os.access(Path(a.build, "sphstream"), os.X_OK):
        p.error(f"--build: {a.build}/sphstream is missing; build first (README)")
    try:
        Bench(a).go()
    except RuntimeError as e:
        sys.exit(f"bench: {e}")


if __name__ == "__main__":
    main()
