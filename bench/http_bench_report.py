"""Prints the HTTP benchmark's figures and its targets as ratios, from the files
bench/run_http_bench.sh left in WORK: each phase's http_load JSON (with the serving processes' CPU
time) and latencies, the in-process forward times (hand_pipeline_bench's JSON), the probe
answers, the RSS readings.

    http_bench_report.py WORK CORES MODELS ROUNDS RSS_RECOGNITIONS

Recognition phases ran in ROUNDS short slices, taking turns; a table pools a phase's slices, and
a target's ratio is the median of its ratios within each round, where both sides met the same
load on a shared machine.
"""

import glob
import json
import os
import statistics
import sys

work, cores, models = sys.argv[1], int(sys.argv[2]), sys.argv[3]
rounds, rss_recognitions = int(sys.argv[4]), int(sys.argv[5])


def path(name):
    return os.path.join(work, name)


def load(name):
    with open(path(name)) as f:
        return json.load(f)


def phase(name):
    result = load(name + ".json")
    result["cpu_ms"] = 1000.0 * result["server_cpu_s"] / max(result["requests"], 1)
    return result


def percentile(values, p):
    """Nearest rank, as http_load computes it."""
    values = sorted(values)
    return values[max(1, min(len(values), -(-len(values) * p // 100))) - 1] if values else 0.0


def pooled(name):
    """A recognition phase over its rounds: counts summed, percentiles of all latencies."""
    slices = [phase(f"{name}_r{r}") for r in range(1, rounds + 1)]
    samples = []
    for r in range(1, rounds + 1):
        with open(path(f"{name}_r{r}.samples")) as f:
            samples += [float(line) for line in f]
    seconds = sum(s["seconds"] for s in slices)
    cpu = sum(s["server_cpu_s"] for s in slices)
    requests = sum(s["requests"] for s in slices)
    return {"rps": len(samples) / seconds, "p50_ms": percentile(samples, 50),
            "p99_ms": percentile(samples, 99), "errors": sum(s["errors"] for s in slices),
            "cpu_ms": 1000.0 * cpu / max(requests, 1), "cores": cpu / seconds, "slices": slices}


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
    answers = []
    for p in sorted(glob.glob(path(stem + "_*.json"))):
        with open(p) as f:
            answers.append(json.load(f))
    runs = {}
    for a in answers:
        if "network_runs" not in a:
            sys.exit(f"{stem}: the answer reports no network_runs; cannot count forward passes")
        for net, n in a["network_runs"].items():
            runs[net] = runs.get(net, 0) + n / len(answers)
    found = sum(1 for a in answers if a.get("hand")) / len(answers)
    return runs, found, answers[0]


def cost(runs, palm, landmark):
    return runs.get("palm_detector", 0) * palm + runs.get("landmark_model", 0) * landmark


def median_of(values):
    return statistics.median(values), values


with open(path("crop_size")) as f:
    kinds = {"frame": "whole frame 640x480", "crop": "hand crop " + f.read().split()[0]}
# Timed as the others but held to no target: a frame whose hand is small, where the crop look sees
# nothing and the palm search answers (present when the shared photo is).
extra = {"small": "small-hand frame 640x480"} if os.path.exists(path("probe_small_0.json")) else {}
ours = {kind: probes("probe_" + kind) for kind in {**kinds, **extra}}
peer = {kind: probes("peer_probe_" + kind) for kind in {**kinds, **extra}}
model = ours["frame"][2]["model"]
variants = len(glob.glob(path("frame_*.jpg")))

# Forward-only latency is wall time on as many OpenCV threads as each server worker uses (the
# server's start-up line names them), measured right before each round's 1-client slice; the compute
# limit uses one thread's CPU time, which other jobs inflate least, measured before and after the
# recognition phases.
before, after = forward_times("forward_before.json"), forward_times("forward_after.json")
with open(path("opencv_threads")) as f:
    opencv_threads, forward_arg = (int(v) for v in f.read().split())
single = {net: statistics.mean([before[(net, 1)][1], after[(net, 1)][1]])
          for net in ("BM_PalmForward", "BM_LandmarkForward")}
per_round = {(kind, r): forward_times(f"forward_{kind}_r{r}.json")
             for kind in kinds for r in range(1, rounds + 1)}

print()
print(f"HTTP benchmark, one run on this machine: {cores} cores, shared with other jobs, so every "
      f"target is a ratio within the run ({rounds} rounds; the median of the rounds' ratios)")
threads_label = f"{opencv_threads} OpenCV thread{'s' * (opencv_threads > 1)}"
print(f"model {model['name']} ({models}); the server with its defaults (--threads {cores}, "
      f"--queue 32, so {threads_label} per forward), the peer Flask under gunicorn -w {cores}")
print(f"images: JPEGs in {variants} variants each, differing in one border pixel and cycled "
      "through, so that no cache could answer a repeat (the server keeps none)")
print()
print("forward-only, in-process (hand_pipeline_bench):")
for net, label in (("BM_PalmForward", "palm detector"), ("BM_LandmarkForward", "landmark model")):
    walls = " ".join(f"{per_round[(k, r)][(net, forward_arg)][0]:.1f}" for r in range(1, rounds + 1)
                     for k in kinds)
    print(f"  {label:15} wall, {threads_label}, before each 1-client slice: {walls} "
          f"ms; 1 thread CPU: {before[(net, 1)][1]:.1f} before, {after[(net, 1)][1]:.1f} after, "
          f"{single[net]:.1f} ms mean")

limits = {}
fwd = {}
print("network runs per request (the answers' network_runs, mean over the variants):")
for kind, label in kinds.items():
    runs, found, _ = ours[kind]
    cpu = cost(runs, single["BM_PalmForward"], single["BM_LandmarkForward"])
    limits[kind] = (cpu, cores * 1000.0 / cpu)
    fwd[kind] = [cost(runs, per_round[(kind, r)][("BM_PalmForward", forward_arg)][0],
                      per_round[(kind, r)][("BM_LandmarkForward", forward_arg)][0])
                 for r in range(1, rounds + 1)]
    print(f"  ours  {label:24} {runs.get('palm_detector', 0):.1f} palm + "
          f"{runs.get('landmark_model', 0):.1f} landmark, hand found {found:4.0%}: forward-only "
          f"{' '.join(f'{v:.1f}' for v in fwd[kind])} ms; compute limit {cores} cores / "
          f"{cpu:.1f} ms single-thread CPU = {limits[kind][1]:.1f} rps")
    runs, found, _ = peer[kind]
    print(f"  peer  {label:24} {runs.get('palm_detector', 0):.1f} palm + "
          f"{runs.get('landmark_model', 0):.1f} landmark, hand found {found:4.0%}")
for kind, label in extra.items():
    for who, answers in (("ours", ours), ("peer", peer)):
        runs, found, _ = answers[kind]
        cpu = cost(runs, single["BM_PalmForward"], single["BM_LandmarkForward"])
        print(f"  {who:5} {label:24} {runs.get('palm_detector', 0):.1f} palm + "
              f"{runs.get('landmark_model', 0):.1f} landmark, hand found {found:4.0%}: "
              f"{cpu:.1f} ms single-thread forward CPU (no target)")

print()
print(f"{'recognition (POST /v1/recognize, raw JPEG)':48} {'rps':>8} {'p50 ms':>8} {'p99 ms':>8} "
      f"{'errors':>7} {'CPU ms/req':>10} {'cores':>6}")
results = {}
for kind, label in {**kinds, **extra}.items():
    for who in ("ours", "peer"):
        for c in (1, 2, 8):
            name = f"{who}_{kind}_c{c}"
            if not os.path.exists(path(name + "_r1.json")):
                continue
            r = results[name] = pooled(name)
            print(f"  {who + ' ' + label + ', ' + str(c) + ' client' + ('s' if c > 1 else ''):46} "
                  f"{r['rps']:8.1f} {r['p50_ms']:8.1f} {r['p99_ms']:8.1f} {r['errors']:7d} "
                  f"{r['cpu_ms']:10.1f} {r['cores']:6.2f}")
print("  (CPU: of the serving processes, the peer's gunicorn and its workers; cores: the CPU "
      "they got per second of the phase)")

print()
print(f"{'affordances (clients)':48} {'rps':>8} {'p50 ms':>8} {'p99 ms':>8} {'errors':>7} "
      f"{'CPU us/req':>10} {'req/conn':>9}")
for name, label in (("trivial_get_c8", "GET /health, 8 (the cheapest route)"),
                    ("reads_c1", "GET /v1/objects/apple, 1"),
                    ("reads_c8", "GET /v1/objects/apple, 8"),
                    ("writes_c1", "POST /v1/objects/bench-jar/observations, 1"),
                    ("writes_c8", "POST /v1/objects/bench-jar/observations, 8")):
    r = results[name] = phase(name)
    print(f"  {label:46} {r['rps']:8.0f} {r['p50_ms']:8.2f} {r['p99_ms']:8.2f} {r['errors']:7d} "
          f"{1000 * r['cpu_ms']:10.1f} {r['requests'] / max(r['connects'], 1):9.1f}")
self_test = load("generator_self_test.json")
print(f"  (req/conn: requests per connection the clients opened; the generator alone, against a "
      f"canned responder in its own process, 8 connections: {self_test['rps']:.0f} rps)")

with open(path("rss_series")) as f:
    series = [tuple(int(v) for v in line.split()) for line in f]
rss_phases = [phase(os.path.basename(p)[:-5]) for p in sorted(glob.glob(path("rss_*.json")))]
rss_count = sum(r["requests"] for r in rss_phases)
(_, rss_start), (_, rss_end) = series[0], series[-1]
halfway = [kb for n, kb in series if n == rss_recognitions * 55 // 100]
print()
print(f"memory (VmRSS of a fresh server over {rss_count} requests, 8 clients: {rss_recognitions} "
      f"recognitions of hand crops, then {rss_count - rss_recognitions} affordance reads; "
      f"{sum(r['errors'] for r in rss_phases)} errors):")
print("  " + ", ".join(f"{kb / 1024:.1f} MiB after {n}" for n, kb in series))
if halfway:
    at_end = [kb for n, kb in series if n == rss_recognitions][0]
    print(f"  over the second half of the recognitions: {100 * (at_end / halfway[0] - 1):+.2f}%; "
          f"over the reads: {100 * (rss_end / at_end - 1):+.2f}%")

targets = []
unequal = []


def per_round_rps(name):
    return [s["rps"] for s in results[name]["slices"]]


for kind, label in kinds.items():
    c1 = results[f"ours_{kind}_c1"]["slices"]
    c8, p8 = per_round_rps(f"ours_{kind}_c8"), per_round_rps(f"peer_{kind}_c8")
    targets += [
        (f"{label}: p50 at 1 client / forward-only",
         median_of([s["p50_ms"] / f for s, f in zip(c1, fwd[kind])]), "<=", 1.1),
        (f"{label}: rps 8 clients / 1 client",
         median_of([a / s["rps"] for a, s in zip(c8, c1)]), ">=", 1.8),
        (f"{label}: rps 8 clients / compute limit ({limits[kind][1]:.1f} rps)",
         median_of([a / limits[kind][1] for a in c8]), ">=", 0.9),
        (f"{label}: rps 8 clients, ours / peer",
         median_of([a / b for a, b in zip(c8, p8)]), ">=", 1.2 if kind == "frame" else 2.0),
    ]
    if peer[kind][1] < ours[kind][1]:
        unequal.append(f"on the {label} the peer found a hand in {peer[kind][1]:.0%} of the images "
                       f"and we in {ours[kind][1]:.0%}: its answers without a hand cost it only "
                       "the palm detector, so ours / peer there compares unequal work")
targets += [
    ("affordance reads, 8 clients: rps / 20000", (results["reads_c8"]["rps"] / 20000, []), ">=",
     1.0),
    (f"RSS growth from start over {rss_count} requests, %",
     (100 * (rss_end / rss_start - 1), []), "<", 5.0),
]
print()
print(f"{'targets':70} {'ratio':>6}  target           {'rounds':>16}")
unmet = 0
for label, (value, each), op, target in targets:
    met = {"<=": value <= target, ">=": value >= target, "<": value < target}[op]
    unmet += not met
    print(f"  {label:68} {value:6.2f}  {op} {target:<4} {'met' if met else 'NOT MET':8} "
          f"{' '.join(f'{v:.2f}' for v in each):>16}")
errors = sum(r["errors"] for r in results.values()) + sum(r["errors"] for r in rss_phases)
print(f"{len(targets) - unmet} of {len(targets)} targets met; {errors} errors in all phases")
for kind, label in extra.items():
    c8 = median_of([a / b for a, b in zip(per_round_rps(f"ours_{kind}_c8"),
                                          per_round_rps(f"peer_{kind}_c8"))])
    print(f"no target: {label}, rps 8 clients, ours / peer {c8[0]:.2f} (rounds "
          f"{' '.join(f'{v:.2f}' for v in c8[1])}): a frame the crop look cannot answer")
for note in unequal:
    print("note: " + note)
print("load-independent view (CPU time, which other jobs on the machine inflate least):")
for kind, label in kinds.items():
    c8, cpu = results[f"ours_{kind}_c8"], limits[kind][0]
    print(f"  {label}, 8 clients: the server got {c8['cores']:.2f} of {cores} cores and spent "
          f"{c8['cpu_ms']:.1f} ms CPU per request, {c8['cpu_ms'] / cpu:.2f}x its networks' "
          f"single-thread forward CPU ({cpu:.1f} ms; with every core its own, 0.9x the limit "
          f"needs at most {1 / 0.9:.2f}x); the peer {results[f'peer_{kind}_c8']['cpu_ms']:.1f} ms")
