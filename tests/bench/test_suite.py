"""The benchmark suite (bench/run.sh) end to end on a small --quick run: results.json validates
against bench/suite/results.schema.json, its numbers are consistent with what they claim (the
exact row has error 0 and is on the Pareto front, the full-resolution cpu column agrees with the
exact image to float precision, the front is the non-dominated set), the plots and REPORT.md are
written, and --compare of a run against itself gives ratio 1 for every figure."""
import json
import os
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("SPHSTREAM_BUILD", ROOT / "build"))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    cmd = ["bash", str(ROOT / "bench" / "run.sh"), "-o", str(out / "run"), "--quick",
           "--sizes", "1e4,3e4", "--error-n", "1e4", "--repeat", "1", "--build", str(BUILD),
           "--data", str(out / "data")]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    return out / "run", json.loads((out / "run" / "results.json").read_text())


def test_results_validate_against_the_schema(run):
    _, r = run
    schema = json.loads((ROOT / "bench" / "suite" / "results.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.validate(r, schema, format_checker=jsonschema.FormatChecker())
    assert r["profile"] == "quick"
    assert not [n for n in r["notes"] if n.startswith("skipped")], r["notes"]
    assert r["machine"]["backend_auto"] in ("gl", "cpu")
    assert {t["stage"] for t in r["throughput"]} >= {"preprocess"}
    assert sorted({t["particles"] for t in r["throughput"] if t["stage"] == "preprocess"}) == [
        10000, 30000]


def test_error_rows_mean_what_they_say(run):
    _, r = run
    for scene in {e["scene"] for e in r["error_vs_time"]}:
        rows = [e for e in r["error_vs_time"] if e["scene"] == scene]
        exact = [e for e in rows if e["setting"]["backend"] == "reference"]
        assert len(exact) == 1 and exact[0]["rel_l2"] == 0 and exact[0]["pareto"], scene
        for e in rows:  # the front is exactly the set no other row dominates
            dominated = any(o is not e and o["seconds"] <= e["seconds"] and
                            o["rel_l2"] <= e["rel_l2"] and
                            (o["seconds"], o["rel_l2"]) != (e["seconds"], e["rel_l2"])
                            for o in rows)
            assert e["pareto"] == (not dominated), (scene, e["setting"])
    column = [e for e in r["error_vs_time"] if e["mode"] == "column"]
    full = [e for e in column if e["setting"] == {"backend": "cpu", "splat_max_radius": 0}]
    # No 2D level of detail: float against double, 1e-5 as in tests/cpu (measured ~5e-7).
    assert len(full) == 1 and 0 < full[0]["rel_l2"] < 1e-5
    # The level of detail costs accuracy monotonically in R at these settings.
    lod = sorted((e for e in column if e["setting"]["backend"] == "cpu" and
                  e["setting"]["splat_max_radius"] > 0), key=lambda e: e["setting"]["splat_max_radius"])
    assert [e["rel_l2"] for e in lod] == sorted((e["rel_l2"] for e in lod), reverse=True)
    assert all(e["rel_l2"] < 0.1 for e in lod)
    if (BUILD / "bench" / "plummer_error").exists():  # 10⁴ particles: noise-limited, ~0.1
        assert all(0 < e["rel_l2_vs_analytic"] < 0.5 for e in column), column


def test_frames_and_memory_are_measured(run):
    _, r = run
    still = [f for f in r["frames"] if "frame_ms" not in f]
    assert sorted(f["particles"] for f in still) == [10000, 30000]
    fly = [f for f in r["frames"] if "frame_ms" in f]
    assert len(fly) == 1 and len(fly[0]["frame_ms"]) == fly[0]["frames"] == 12
    for f in r["frames"]:
        assert f["p95_ms"] >= f["median_ms"] > 0
    for m in r["memory"]:  # RSS of a real process: more than 1 MiB, less than the machine
        assert 2**20 < m["peak_rss_bytes"] < r["machine"]["memory_bytes"]


def test_plots_and_report_are_written(run):
    out, r = run
    report = (out / "REPORT.md").read_text()
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert {"throughput_memory.png", "frame_time_vs_n.png", "fly_through.png"} <= set(pngs)
    assert sum(p.startswith("error_vs_time-") for p in pngs) == 4  # column, dvr, dam break x2
    for name in pngs:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"]({name})" in report
    assert r["machine"]["commit"] in report


def test_compare_of_a_run_with_itself_is_all_ones(run):
    out, _ = run
    p = subprocess.run([sys.executable, str(ROOT / "bench" / "suite" / "run.py"), "--compare",
                        str(out / "results.json"), str(out / "results.json")],
                       capture_output=True, text=True, check=True)
    lines = p.stdout.strip().splitlines()
    assert len(lines) > 20
    for line in lines[1:]:
        assert line.endswith("x1.000"), line


def test_bad_options_are_refused_by_name(tmp_path):
    p = subprocess.run(["bash", str(ROOT / "bench" / "run.sh"), "-o", str(tmp_path / "x"),
                        "--sizes", "1e4,0.5"], capture_output=True, text=True)
    assert p.returncode != 0 and "--sizes: 0.5" in p.stderr
    assert not (tmp_path / "x").exists()
