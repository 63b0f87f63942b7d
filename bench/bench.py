#!/usr/bin/env python3
"""sqfilm benchmarks: one combined table from the two C++ executables and the Python binding.

    python bench/bench.py [--quick] [--edges 0.16,0.08,0.04] [--warm 10] [--bin-dir DIR] [--csv FILE]

Runs ``bench_kernels --csv`` and ``bench_equilibrium --csv`` (found in ``--bin-dir``, else
``build/dev`` next to this script, else the installed package's ``sqfilm/bin``), then times
``sqfilm._core.Film.equilibrate`` through the binding on the same cases (the sphere and the flat
lam = 10 cube at z0 = 4.5, attached film from the plane z = 5, Sizing(edge, 0.4, 0.3), default
SolverOptions), and prints one table.  The machine is shared and noisy, so every time is a best of
N or a median, and the table reports ratios measured in the same run (forces / area-gradient,
evaluate / area-gradient, Python / C++ warm step, binding wall time / solver-reported time).

Targets: area+gradient <= 50 ns/face; warm re-equilibrium of a ~10k-face film
<= 20 ms; force/torque evaluation <= 10 % of one area-gradient evaluation.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
EXES = ("bench_kernels", "bench_equilibrium")

R_C, H, R_S, Z0, PLANE, EDGE_FAR, GROWTH, DZ = 4.0, 10.0, 1.0, 4.5, 5.0, 0.4, 0.3, 0.005


def find_bin_dir(explicit: str | None) -> Path:
    candidates = []
    if explicit:
        candidates.append(Path(explicit))
    if os.environ.get("SQFILM_BENCH_DIR"):
        candidates.append(Path(os.environ["SQFILM_BENCH_DIR"]))
    candidates.append(ROOT / "build" / "dev")
    for d in candidates:
        if all((d / e).is_file() and os.access(d / e, os.X_OK) for e in EXES):
            return d
    sys.exit("bench.py: bench_kernels / bench_equilibrium not found (looked in: "
             + ", ".join(str(c) for c in candidates) + "); build them with `ninja -C build/dev "
             "bench_kernels bench_equilibrium` or pass --bin-dir")


def run_csv(exe: Path, args: list[str]) -> list[dict]:
    t0 = time.perf_counter()
    out = subprocess.run([str(exe), "--csv", *args], check=True, capture_output=True, text=True)
    if out.stderr.strip():
        for line in out.stderr.strip().splitlines():
            print(f"  [{exe.name}] {line}", file=sys.stderr)
    print(f"  {exe.name} {' '.join(args)}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return list(csv.DictReader(io.StringIO(out.stdout)))


def python_timings(lams, edges, warm: int, cold_repeats: int) -> dict:
    """Cold and warm equilibria through the binding: wall time in Python and the solver's own
    SolveReport.seconds (their ratio is the binding overhead)."""
    import numpy as np

    from sqfilm import _core as core

    wall = core.Cylinder(R_C, H)
    opts = core.SolverOptions()
    warm_opts = core.SolverOptions()  # the production warm path (sqfilm.engine.tracker.FilmTracker), as in C++
    out = {}
    for lam in lams:
        vt = 0.5 * (math.pi * R_C**2 * H - core.superquadric_volume(lam, R_S))
        for e in edges:
            best = None
            for _ in range(cold_repeats):
                sq = core.SuperQuadric(lam, R_S, np.array([0.0, 0.0, Z0]), np.eye(3))
                t0 = time.perf_counter()
                film = core.Film.make_attached(wall, sq, PLANE, vt, core.Sizing(e, EDGE_FAR, GROWTH))
                t1 = time.perf_counter()
                rep = film.equilibrate(opts)
                t2 = time.perf_counter()
                if best is None or t2 - t0 < best[0]:
                    best = (t2 - t0, t1 - t0, t2 - t1, rep, film)
            _, build, cold, cold_rep, film = best
            walls, inner, its, evs, fails = [], [], [], [], 0
            R = np.eye(3)
            for _ in range(warm):
                c = np.array(film.object.centre)
                t0 = time.perf_counter()
                rep = film.equilibrate_at(c - np.array([0.0, 0.0, DZ]), R, warm_opts)
                walls.append(time.perf_counter() - t0)
                inner.append(rep.seconds)
                its.append(rep.iterations)
                evs.append(rep.gradient_evaluations)
                fails += not rep.converged
            out[(lam, e)] = dict(
                faces=film.n_faces, build=build, cold=cold, cold_inner=cold_rep.seconds,
                cold_iter=cold_rep.iterations, cold_evals=cold_rep.gradient_evaluations,
                cold_ok=cold_rep.converged,
                warm_mean=statistics.fmean(walls) if walls else float("nan"),
                warm_median=statistics.median(walls) if walls else float("nan"),
                warm_min=min(walls) if walls else float("nan"),
                warm_inner_median=statistics.median(inner) if inner else float("nan"),
                warm_iter=statistics.fmean(its) if its else float("nan"),
                warm_evals=statistics.fmean(evs) if evs else float("nan"),
                warm_failed=fails,
            )
            print(f"  python lam={lam} edge={e}: cold {1e3 * cold:.0f} ms, warm median "
                  f"{1e3 * out[(lam, e)]['warm_median']:.1f} ms", file=sys.stderr)
    return out


def core_provenance(bin_dir: Path) -> list[str]:
    """Which builds are compared: warn when the Python module and the executables were linked at
    different times (the core may have changed in between, and the ratios would mix builds)."""
    notes = []
    try:
        from sqfilm import _core as core

        so = Path(core.__file__).resolve()
        t_so = so.stat().st_mtime
        t_exe = min((bin_dir / e).stat().st_mtime for e in EXES)
        lib = bin_dir / "libsqfilm_core.a"
        notes.append(f"python module: {so} ({time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime(t_so))} UTC)")
        notes.append(f"executables:   {bin_dir} ({time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime(t_exe))} UTC)")
        if lib.is_file():
            t_lib = lib.stat().st_mtime
            stale = [n for n, t in (("python module", t_so), ("executables", t_exe)) if t < t_lib - 1]
            if stale:
                notes.append("WARNING: " + " and ".join(stale) + " older than libsqfilm_core.a: "
                             "rebuild (`ninja -C build/dev`) before comparing C++ and Python")
    except Exception as exc:  # noqa: BLE001
        notes.append(f"provenance unavailable: {exc}")
    try:
        rev = subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, check=True).stdout.strip()
        notes.append(f"git: {rev}")
    except Exception:  # noqa: BLE001
        pass
    return notes


def fmt(x, spec=".1f", scale=1.0):
    try:
        v = float(x) * scale
    except (TypeError, ValueError):
        return "-"
    return "-" if math.isnan(v) else format(v, spec)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, edges 0.16 and 0.08 only")
    ap.add_argument("--edges", help="comma-separated edge lengths near the object")
    ap.add_argument("--warm", type=int, help="warm steps per case (default 10, quick 4)")
    ap.add_argument("--bin-dir", help="directory holding bench_kernels and bench_equilibrium")
    ap.add_argument("--csv", help="also write the combined table to this CSV file")
    ap.add_argument("--no-python", action="store_true", help="skip the timing through the binding")
    a = ap.parse_args(argv)
    sys.stdout.reconfigure(line_buffering=True)

    edges = [float(x) for x in a.edges.split(",")] if a.edges else (
        [0.16, 0.08] if a.quick else [0.16, 0.08, 0.04, 0.02, 0.0125])
    warm = a.warm if a.warm is not None else (4 if a.quick else 10)
    lams = [2, 10]
    edge_arg = ",".join(f"{e:g}" for e in edges)
    bin_dir = find_bin_dir(a.bin_dir)
    quick = ["--quick"] if a.quick else []

    print(f"sqfilm benchmarks {time.strftime('%Y-%m-%d %H:%M:%S')} on {platform.node()} "
          f"({os.cpu_count()} cpus, {platform.processor() or platform.machine()}, Python {platform.python_version()})")
    for n in core_provenance(bin_dir):
        print("  " + n)
    # The kernels are per face, so the finest edges add little; they also run at every edge.
    kern = run_csv(bin_dir / "bench_kernels", [*quick, "--edges", edge_arg])
    eq = run_csv(bin_dir / "bench_equilibrium", [*quick, "--edges", edge_arg, "--warm", str(warm)])
    py = {} if a.no_python else python_timings(lams, edges, warm, 1 if a.quick else 2)

    K = {}
    for r in kern:
        K.setdefault((int(r["lam"]), float(r["edge"])), {})[r["kernel"]] = r
    E = {(int(r["lam"]), float(r["edge"])): r for r in eq}

    cols = ["shape", "edge", "faces", "AG ns/f", "forces %AG", "loop+g %AG", "eval xAG", "cold ms", "cold it",
            "warm ms", "warm min", "warm it", "evals", "us/face", "py warm", "py/C++", "bind ovh"]
    rows = []
    for lam in lams:
        for e in edges:
            k = K.get((lam, float(f"{e:.4g}")), {})
            q = E.get((lam, float(f"{e:.4g}")), {})
            p = py.get((lam, e), {})
            ag = float(k["area_grad"]["seconds"]) if "area_grad" in k else float("nan")
            faces = int(q.get("faces") or (k["area_grad"]["faces"] if "area_grad" in k else 0))
            warm_med = float(q.get("warm_median_ms", "nan"))
            row = {
                "shape": "sphere" if lam == 2 else f"cube{lam}",
                "edge": f"{e:g}",
                "faces": str(faces),
                "AG ns/f": fmt(k.get("area_grad", {}).get("ns_per_face")),
                "forces %AG": fmt(k.get("forces", {}).get("ratio_to_area_grad"), ".0f", 100),
                "loop+g %AG": fmt(k.get("loop_grad", {}).get("ratio_to_area_grad"), ".0f", 100),
                "eval xAG": fmt(k.get("evaluate_grad", {}).get("ratio_to_area_grad"), ".1f"),
                "cold ms": fmt(q.get("cold_ms")),
                "cold it": q.get("cold_iterations", "-"),
                "warm ms": fmt(warm_med),
                "warm min": fmt(q.get("warm_min_ms")),
                "warm it": fmt(q.get("warm_iterations")),
                "evals": fmt(q.get("warm_gradient_evaluations"), ".0f"),
                "us/face": fmt(warm_med / faces if faces else float("nan"), ".1f", 1e3),
                "py warm": fmt(p.get("warm_median"), ".1f", 1e3),
                "py/C++": fmt(p.get("warm_median", float("nan")) * 1e3 / warm_med if warm_med else float("nan"), ".2f"),
                "bind ovh": fmt(p.get("warm_median", float("nan")) / p["warm_inner_median"]
                                if p.get("warm_inner_median") else float("nan"), ".3f"),
            }
            rows.append(row)
            if p and q and (int(p["faces"]) != int(q.get("warm_faces", -1))
                            or abs(p["warm_iter"] - float(q.get("warm_iterations", "nan"))) > 1e-9):
                row["faces"] += "*"

    widths = {c: max(len(c), *(len(r[c]) for r in rows)) for c in cols}
    print()
    print("  ".join(c.rjust(widths[c]) for c in cols))
    for r in rows:
        print("  ".join(r[c].rjust(widths[c]) for c in cols))
    print()
    print("AG ns/f: film_area with gradient per face (best of N); forces/loop+g %AG: film.forces() and\n"
          "loop_integrals with gradients as % of one area+gradient call on the same film; eval xAG:\n"
          "film.evaluate(true) / area+gradient; cold: make_attached_film + equilibrate (solve only, best\n"
          f"of N); warm: median of {warm} steps of dz = -{DZ} + equilibrate (C++), min, mean Newton\n"
          "iterations and gradient evaluations per step; us/face: warm median per face; py warm: the same\n"
          "warm steps through sqfilm._core (median wall time); py/C++: their ratio (same run); bind ovh:\n"
          "Python wall time / SolveReport.seconds. '*': the Python and C++ runs differ in final face\n"
          "count or mean warm iterations (different core builds?), so py/C++ is not a pure timing ratio.")
    ag = [float(r["AG ns/f"]) for r in rows if r["AG ns/f"] != "-"]
    fo = [float(r["forces %AG"]) for r in rows if r["forces %AG"] != "-"]
    print()
    if ag:
        print(f"target area+grad <= 50 ns/face: measured {min(ag):.1f} .. {max(ag):.1f} ns/face")
    if fo:
        print(f"target forces <= 10% of area+grad: measured {min(fo):.0f} .. {max(fo):.0f} %")
    for shape in dict.fromkeys(r["shape"] for r in rows):
        mine = [r for r in rows if r["shape"] == shape and r["faces"].rstrip("*").isdigit()]
        if mine:
            b = min(mine, key=lambda r: abs(math.log(max(int(r["faces"].rstrip("*")), 1) / 1e4)))
            print(f"target warm re-equilibrium of ~10k faces <= 20 ms: {shape} edge {b['edge']} "
                  f"({b['faces']} faces): {b['warm ms']} ms")
    if a.csv:
        with open(a.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=cols)
            w.writeheader()
            w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
