"""Writes results/scale-out/costs.json (to standard output) from the shard timings that
deploy/slurm/measure-costs.sh passes on standard input (one line per campaign:
board config t0 t1 golden_seconds) and from the committed results/rocksample/raw.json."""
import json
import os
import subprocess
import sys

INJECTIONS = 20


def cpu_model():
    for line in open("/proc/cpuinfo"):
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "unknown CPU"


def per_injection(lines):
    out = []
    for line in lines:
        board, config, t0, t1, golden = line.split()
        wall = float(t1) - float(t0)
        out.append({
            "board": board,
            "config": config,
            "injections": INJECTIONS,
            "shard_wall_s": round(wall, 3),
            "golden_s": float(golden),
            "per_injection_s": round((wall - float(golden)) / INJECTIONS, 4),
        })
    return out


def slice_200():
    """The 200-injection slice's mean cost, from SLICE (board config t0 t1 golden)."""
    board, config, t0, t1, golden = os.environ["SLICE"].split()
    wall = float(t1) - float(t0)
    return {
        "board": board,
        "config": config,
        "injections": 200,
        "wall_s": round(wall, 3),
        "golden_s": float(golden),
        "mean_per_injection_s": round((wall - float(golden)) / 200, 4),
    }


def table1_per_episode():
    raw = json.load(open("results/rocksample/raw.json"))
    acc = {}
    for r in raw["records"]:
        if r.get("cpu_seconds") is None:
            continue
        key = (r["map"], r["dim"], r["planner"])
        s, n = acc.get(key, (0.0, 0))
        acc[key] = (s + r["cpu_seconds"], n + 1)
    order = {"5x5": 0, "7x7": 1, "15x15": 2}
    rows = sorted(acc.items(), key=lambda kv: (order.get(kv[0][0], 9), kv[0][1], kv[0][2]))
    return [
        {"map": m, "dim": d, "planner": p, "episodes": n, "mean_cpu_s": round(s / n, 4)}
        for (m, d, p), (s, n) in rows
    ]


def main():
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    out = {
        "machine": f"{cpu_model()}, {os.cpu_count()} logical cores",
        "commit": commit,
        "command": "bash deploy/slurm/measure-costs.sh",
        "per_injection": per_injection(sys.stdin),
        "slice_200": slice_200(),
        "table1_per_episode": table1_per_episode(),
    }
    json.dump(out, sys.stdout, indent=2)
    sys.stdout.write("\n")
    sl = out["slice_200"]
    print(f"{sl['board']}/{sl['config']}: first 200 injections {sl['wall_s']} s, "
          f"mean {sl['mean_per_injection_s']} s per injection", file=sys.stderr)
    for i in out["per_injection"]:
        print(f"{i['board']}/{i['config']}: {i['per_injection_s']} s per injection, "
              f"golden run {i['golden_s']} s", file=sys.stderr)


if __name__ == "__main__":
    main()
