#!/usr/bin/env python3
"""BTF decode time over GGX evaluation time, per query set, from one run.

Runs btf_eval_bench and prints, per query set, each material's CPU time per
evaluate() and its ratio to the GGX conductor's (the goal: LPCA decode at
most 3x), two ways:
  sequential   BM_Evaluate/<queries>/<material>: every material timed on the
               same queries one after the other (median of --repetitions);
  interleaved  BM_DecodeRatio/<queries>/<material>: GGX and the material
               taking turns on batches of 256 queries; the median of the
               per-batch ratios and its quartiles (each the median over
               the repetitions). On a shared machine this is the
               figure to quote: a slow spell hits both sides of a batch.

Query sets (bench_queries.h): random, render (one lookup at a time) and
vertices (the render lookups per path vertex, as the integrator makes them:
a BTF decodes a vertex's light and material sample together, GGX evaluates
each; times are per vertex, 1.92 lookups on average). The lpca151_128 rows
build their model first (about 90 s and 7.5 GB).

  tests/bench/btf/decode_ratio.py --bench build/tests/bench/btf/btf_eval_bench [--repetitions 5] [--json out.json]
"""
import argparse
import json
import os
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bench", required=True, help="the btf_eval_bench binary")
    ap.add_argument("--repetitions", type=int, default=5)
    ap.add_argument("--min-time", default="0.3", help="--benchmark_min_time per repetition, seconds")
    ap.add_argument("--json", help="also write the table here")
    args = ap.parse_args()
    load_before = os.getloadavg()
    cmd = [args.bench, "--benchmark_filter=BM_Evaluate/|BM_DecodeRatio/", "--benchmark_format=json",
           "--benchmark_repetitions=%d" % args.repetitions, "--benchmark_report_aggregates_only=true",
           "--benchmark_min_time=%s" % args.min_time]
    try:
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    except subprocess.CalledProcessError:
        # Older Google Benchmark wants a plain number; newer ones accept "0.3s" too.
        cmd[-1] = "--benchmark_min_time=%ss" % args.min_time
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    load_after = os.getloadavg()
    rows, interleaved = {}, {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name", "median") != "median":
            continue
        name = b["run_name"] if "run_name" in b else b["name"]
        kind, queries, material = name.split("/")[:3]
        if kind == "BM_DecodeRatio":
            # The median aggregate holds each counter's median over repetitions.
            interleaved[(queries, material)] = (b["ratio_to_ggx"], b["ratio_q25"], b["ratio_q75"])
            continue
        scale = {"ns": 1, "us": 1e3, "ms": 1e6}[b.get("time_unit", "ns")]
        rows.setdefault(queries, {})[material] = b["cpu_time"] * scale
    table = []
    for queries, materials in rows.items():
        ggx = materials.get("ggx")
        for material, ns in materials.items():
            ratio, q25, q75 = interleaved.get((queries, material), (None, None, None))
            table.append({"queries": queries, "material": material, "cpu_ns": ns, "ratio_to_ggx": ns / ggx if ggx else None,
                          "interleaved_ratio": ratio, "interleaved_q25": q25, "interleaved_q75": q75})
    print("load average before %.2f %.2f %.2f, after %.2f %.2f %.2f" % (load_before + load_after))
    width = max([len("material")] + [len(r["material"]) for r in table])
    print("%-9s %-*s %10s %8s %13s %13s" % ("queries", width, "material", "CPU ns", "/ GGX", "interleaved", "quartiles"))
    nan = float("nan")
    for r in table:
        quartiles = "" if r["interleaved_ratio"] is None else "%.2f-%.2f" % (r["interleaved_q25"], r["interleaved_q75"])
        interleaved_ratio = "-" if r["interleaved_ratio"] is None else "%.2f" % r["interleaved_ratio"]
        print("%-9s %-*s %10.1f %8.2f %13s %13s" % (r["queries"], width, r["material"], r["cpu_ns"],
                                                    r["ratio_to_ggx"] or nan, interleaved_ratio, quartiles or "-"))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"load_before": load_before, "load_after": load_after, "rows": table}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
