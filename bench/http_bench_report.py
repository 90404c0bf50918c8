"""Prints the HTTP benchmark's figures and its targets as ratios, from the files
bench/run_http_bench.sh left in WORK: phase results (http_load's JSON plus the serving processes'
CPU time), the in-process forward times (hand_pipeline_bench's JSON), probe answers, RSS readings.

    http_bench_report.py WORK CORES MODELS
"""

import glob
import json
import os
import statistics
import sys

work, cores, models = sys.argv[1], int(sys.argv[2]), sys.argv[3]


def load(name):
    with open(os.path.join(work, name)) as f:
        return json.load(f)


def phase(name):
    return load(name + ".json")


def read_number(name):
    with open(os.path.join(work, name)) as f:
        return float(f.read().split()[0])


def forward_times(name):
    """Per (network, threads argument) from Google Benchmark's JSON: the median wall ms, the mean
    CPU ms of the benchmark's thread (all of the work when OpenCV has one thread), OpenCV's
    thread count."""
    out = {}
    for b in load(name)["benchmarks"]:
        if b.get("error_occurred"):
            sys.exit(f"hand_pipeline_bench: {b['name']}: {b.get('error_message')}")
        assert b["time_unit"] == "ms"
        net, threads = b["name"].split("/")[:2]
        out[(net, int(threads))] = (b["median_ms"], b["cpu_time"], int(b["opencv_threads"]))
    return out


def probes(stem):
    """Mean network runs and the share of answers with a hand, over the image's variants."""
    paths = sorted(glob.glob(os.path.join(work, stem + "_*.json")))
    answers = [json.load(open(p)) for p in paths]
    runs = {}
    for a in answers:
        if "network_runs" not in a:
            sys.exit(f"{stem}: the answer reports no network_runs; cannot count forward passes")
        for net, n in a["network_runs"].items():
            runs[net] = runs.get(net, 0) + n / len(answers)
    found = sum(1 for a in answers if a.get("hand")) / len(answers)
    return runs, found, answers[0]


# Measured before and after the recognition phases; the ratios use their means. Forward-only
# latency is wall time with OpenCV's default threads, as one request on an idle server gets; the
# compute limit uses the CPU time of one thread, which other jobs on the machine inflate least.
before, after = forward_times("forward_before.json"), forward_times("forward_after.json")
forward = {key: tuple(statistics.mean([before[key][i], after[key][i]]) for i in range(2))
           for key in before}
opencv_threads = before[("BM_PalmForward", 0)][2]
palm_ms, landmark_ms = forward[("BM_PalmForward", 0)][0], forward[("BM_LandmarkForward", 0)][0]
palm_1t, landmark_1t = forward[("BM_PalmForward", 1)][1], forward[("BM_LandmarkForward", 1)][1]

kinds = {"frame": "whole frame 640x480", "crop": "hand crop " + open(os.path.join(work, "crop_size")).read().split()[0]}
ours, peer = {}, {}
for kind in kinds:
    ours[kind] = probes("probe_" + kind)
    peer[kind] = probes("peer_probe_" + kind)
model = ours["frame"][2]["model"]
variants = len(glob.glob(os.path.join(work, "frame_*.jpg")))


def cost(runs, palm, landmark):
    return runs.get("palm_detector", 0) * palm + runs.get("landmark_model", 0) * landmark


print()
print(f"HTTP benchmark, one run on this machine: {cores} cores (shared with other jobs, so "
      "figures are compared as ratios within the run)")
print(f"model {model['name']} ({models}); the server with its defaults (--threads 4), the peer "
      f"Flask under gunicorn -w {cores}")
print(f"images: JPEGs in {variants} variants each, differing in one border pixel and cycled "
      "through, so that no cache could answer a repeat (the server keeps none)")
print()
print("forward-only, in-process (hand_pipeline_bench, before and after the recognition phases, "
      "and their mean):")
print(f"  {'':16} {'wall ms, ' + str(opencv_threads) + ' threads (median)':>34} "
      f"{'1 thread, wall ms':>24} {'1 thread, CPU ms':>24}")
for net, label in (("BM_PalmForward", "palm detector"), ("BM_LandmarkForward", "landmark model")):
    cells = [f"{before[(net, t)][i]:6.1f} {after[(net, t)][i]:6.1f} -> {forward[(net, t)][i]:6.1f}"
             for t, i in ((0, 0), (1, 0), (1, 1))]
    print(f"  {label:16} {cells[0]:>34} {cells[1]:>24} {cells[2]:>24}")
print("network runs per request (the answers' network_runs, mean over the variants), "
      "and what they cost:")
limits = {}
for kind, label in kinds.items():
    runs, found, _ = ours[kind]
    fwd, single = cost(runs, palm_ms, landmark_ms), cost(runs, palm_1t, landmark_1t)
    limits[kind] = (fwd, single, cores * 1000.0 / single)
    print(f"  ours  {label:24} {runs.get('palm_detector', 0):.1f} palm + "
          f"{runs.get('landmark_model', 0):.1f} landmark, hand found {found:4.0%}: forward-only "
          f"{fwd:.1f} ms; compute limit {cores} cores / {single:.1f} ms single-thread CPU = "
          f"{limits[kind][2]:.1f} rps")
    runs, found, _ = peer[kind]
    print(f"  peer  {label:24} {runs.get('palm_detector', 0):.1f} palm + "
          f"{runs.get('landmark_model', 0):.1f} landmark, hand found {found:4.0%}")

print()
print(f"{'recognition (POST /v1/recognize, raw JPEG)':48} {'rps':>8} {'p50 ms':>8} {'p99 ms':>8} "
      f"{'errors':>7} {'CPU ms/req':>10} {'cores':>6}")


def row(name, label):
    """One phase; CPU is the serving processes' (the peer's: gunicorn and its workers)."""
    r = phase(name)
    r["cpu_ms"] = 1000.0 * r["server_cpu_s"] / r["requests"] if r["requests"] else 0.0
    print(f"  {label:46} {r['rps']:8.1f} {r['p50_ms']:8.1f} {r['p99_ms']:8.1f} {r['errors']:7d} "
          f"{r['cpu_ms']:10.1f} {r['server_cpu_s'] / r['seconds']:6.2f}")
    return r


results = {}
for kind, label in kinds.items():
    for who in ("ours", "peer"):
        for c in (1, 2, 8):
            name = f"{who}_{kind}_c{c}"
            if os.path.exists(os.path.join(work, name + ".json")):
                results[name] = row(name, f"{who} {label}, {c} client{'s' if c > 1 else ''}")

print()
print(f"{'affordances (8 or 1 clients)':48} {'rps':>8} {'p50 ms':>8} {'p99 ms':>8} {'errors':>7} "
      f"{'CPU us/req':>10} {'connects':>9}")
for name, label in (("trivial_get_c8", "GET /health, 8 (the cheapest route)"),
                    ("reads_c1", "GET /v1/objects/apple, 1"),
                    ("reads_c8", "GET /v1/objects/apple, 8"),
                    ("writes_c1", "POST /v1/objects/bench-jar/observations, 1"),
                    ("writes_c8", "POST /v1/objects/bench-jar/observations, 8")):
    r = results[name] = phase(name)
    print(f"  {label:46} {r['rps']:8.0f} {r['p50_ms']:8.2f} {r['p99_ms']:8.2f} {r['errors']:7d} "
          f"{1e6 * r['server_cpu_s'] / r['requests']:10.1f} {r['connects']:9d}")
self_test = load("generator_self_test.json")
print(f"  (connects: connections the clients opened; the server closes each after 5 requests. "
      f"The generator alone, against a canned responder in its own process, 8 connections: "
      f"{self_test['rps']:.0f} rps, so it is not what limits these figures)")

rss_start, rss_warm, rss_after = (read_number(n) for n in ("rss_start", "rss_warm", "rss_after"))
rss_phases = [phase(n) for n in ("rss_first", "rss_recognitions", "rss_reads")
              if os.path.exists(os.path.join(work, n + ".json"))]
rss_count = sum(r["requests"] for r in rss_phases)
recognitions = rss_phases[0]["requests"] + rss_phases[1]["requests"]
print()
print(f"memory (VmRSS of a fresh server over {rss_count} requests, 8 clients: {recognitions} "
      f"recognitions of hand crops, then {rss_count - recognitions} affordance reads; "
      f"{sum(r['errors'] for r in rss_phases)} errors): {rss_start / 1024:.1f} MiB at start "
      f"(ready, before any request), {rss_warm / 1024:.1f} MiB after the first "
      f"{rss_phases[0]['requests']} recognitions, {rss_after / 1024:.1f} MiB at the end: "
      f"{100 * (rss_after / rss_warm - 1):+.2f}% after the first")

targets = []
unequal = []
for kind, label in kinds.items():
    fwd, single, limit = limits[kind]
    c1, c2, c8 = (results[f"ours_{kind}_c{c}"] for c in (1, 2, 8))
    targets += [
        (f"{label}: p50 at 1 client / forward-only ({c1['p50_ms']:.1f} / {fwd:.1f} ms)",
         c1["p50_ms"] / fwd, "<=", 1.1),
        (f"{label}: rps 8 clients / 1 client ({c8['rps']:.1f} / {c1['rps']:.1f})",
         c8["rps"] / c1["rps"], ">=", 1.8),
        (f"{label}: rps 8 clients / compute limit ({c8['rps']:.1f} / {limit:.1f})",
         c8["rps"] / limit, ">=", 0.9),
        (f"{label}: rps 8 clients, ours / peer ({c8['rps']:.1f} / "
         f"{results[f'peer_{kind}_c8']['rps']:.1f})",
         c8["rps"] / results[f"peer_{kind}_c8"]["rps"], ">=", 1.2 if kind == "frame" else 2.0),
    ]
    if peer[kind][1] < ours[kind][1]:
        unequal.append(f"on the {label} the peer found a hand in {peer[kind][1]:.0%} of the images "
                       f"and we in {ours[kind][1]:.0%}: its answers without a hand cost it only "
                       "the palm detector, so ours / peer there compares unequal work")
targets += [
    (f"affordance reads, 8 clients (rps / 20000)", results["reads_c8"]["rps"] / 20000, ">=", 1.0),
    (f"RSS growth from start over {rss_count} requests ({rss_start / 1024:.1f} -> "
     f"{rss_after / 1024:.1f} MiB), %", 100 * (rss_after / rss_start - 1), "<", 5.0),
]
print()
print("targets                                                                     ratio  target")
unmet = 0
for label, value, op, target in targets:
    met = {"<=": value <= target, ">=": value >= target, "<": value < target}[op]
    unmet += not met
    print(f"  {label:72} {value:6.2f}  {op} {target:<4} {'met' if met else 'NOT MET'}")
errors = sum(r["errors"] for r in results.values()) + sum(r["errors"] for r in rss_phases)
print(f"{len(targets) - unmet} of {len(targets)} targets met; {errors} errors in all phases")
for note in unequal:
    print("note: " + note)
print("load-independent view (CPU time, which other jobs on the machine inflate least):")
for kind, label in kinds.items():
    c8, single = results[f"ours_{kind}_c8"], limits[kind][1]
    print(f"  {label}, 8 clients: the server got {c8['server_cpu_s'] / c8['seconds']:.2f} of "
          f"{cores} cores and spent {c8['cpu_ms']:.1f} ms CPU per request, "
          f"{c8['cpu_ms'] / single:.2f}x its networks' single-thread forward CPU "
          f"({single:.1f} ms; at most {1 / 0.9:.2f}x reaches 0.9x the limit on an idle machine); "
          f"the peer {results[f'peer_{kind}_c8']['cpu_ms']:.1f} ms")
