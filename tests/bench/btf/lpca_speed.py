#!/usr/bin/env python3
"""LPCA speed benchmark: the fast LPCA (randomised-SVD pre-reduction,
reduced-space Kambhatla-Leen, OpenMP) against the plain full-dimension loop,
in the same run, on a synthetic 128 x 128 texel BTF with 79 x 79 directions
(first seven Bonn rings) x RGB, K = 16, C = 8, on 2 threads. Goal: fast
<= 60 s, >= 10x faster than plain, RMSE <= 1.01 x plain. --plain-iterations
N runs the plain loop N iterations and extrapolates its time to the number
of iterations the fast loop needed (say so when reporting). Appends a CSV row.

  tests/bench/btf/lpca_speed.py --tool build/btf/dome-btf --out out/btf-lpca
"""
import argparse
import json
import subprocess
from pathlib import Path


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tool", default="build/btf/dome-btf")
    p.add_argument("--out", default="out/btf-lpca")
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--rings", type=int, default=7)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--plain-iterations", type=int, default=0)
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    cmd = [a.tool, "bench", "--what", "lpca", "--size", str(a.size), "--rings", str(a.rings), "-k", "16", "-c", "8",
           "-j", str(a.threads), "--plain-iterations", str(a.plain_iterations), "--json", "--quiet"]
    j = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    (out / f"lpca_{a.size}.json").write_text(json.dumps(j, indent=2))
    csv = out / "lpca_speed.csv"
    if not csv.exists():
        csv.write_text("texels,dimension,threads,fast_s,fast_cpu_s,fast_iterations,fast_rmse,plain_s,plain_cpu_s,"
                       "plain_iterations_run,plain_extrapolated,plain_rmse,speedup,cpu_speedup,rmse_ratio\n")
    f, q = j["fast"], j["plain"]
    with csv.open("a") as fh:
        fh.write(f"{j['texels']},{j['dimension']},{j['threads']},{f['seconds']:.2f},{f['cpu_seconds']:.2f},{f['iterations']},"
                 f"{f['rmse']:.6g},{q['seconds']:.2f},{q['cpu_seconds']:.2f},{q['iterations_run']},{q['extrapolated']},"
                 f"{q['rmse']:.6g},{j['speedup']:.2f},{j['cpu_speedup']:.2f},{j['rmse_ratio']:.4f}\n")
    print(json.dumps({k: v for k, v in j.items() if k not in ("fast", "plain")}, indent=2))
    print(f"fast {f['seconds']:.1f} s, plain {q['seconds']:.1f} s{' (extrapolated)' if q['extrapolated'] else ''}")


if __name__ == "__main__":
    main()
