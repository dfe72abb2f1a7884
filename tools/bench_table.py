#!/usr/bin/env python3
"""Prints the BENCHMARKS.md table from criterion's last run.

Run `cargo bench --bench shading` first; this reads the medians criterion
saved under target/criterion/ and prints ns per sample and the ratios to
the glam loop and to the floor kernel of the same group (same run)."""
import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
sizes = {"1Ki": 1 << 10, "64Ki": 1 << 16, "16Mi": 1 << 24}


def median_ns(path):
    est = json.loads((path / "new" / "estimates.json").read_text())
    return est["median"]["point_estimate"]


rows = []
for model in ("lambert", "phong"):
    for size, n in sizes.items():
        group = root / f"{model}_{size}"
        if not group.is_dir():
            continue
        results = {}
        for bench in sorted(p for p in group.rglob("new") if (p / "estimates.json").exists()):
            name = str(bench.parent.relative_to(group))
            results[name] = median_ns(bench.parent) / n
        glam = results.get("glam_loop")
        floor = results.get("floor")
        for name, ns in results.items():
            vs_glam = f"{glam / ns:.1f}x faster" if glam and name != "glam_loop" else ""
            vs_floor = f"{ns / floor:.2f}x" if floor and name != "floor" else ""
            rows.append((model, size, name, ns, vs_glam, vs_floor))

print("| group | size | benchmark | median ns/sample | vs glam loop | vs floor |")
print("|---|---|---|---:|---:|---:|")
for model, size, name, ns, vs_glam, vs_floor in rows:
    print(f"| {model} | {size} | {name} | {ns:.3f} | {vs_glam} | {vs_floor} |")
