"""Speed of one sweep on three executors: serial, 2 local processes, a Dask LocalCluster of 2 workers.

Run:  python benchmarks/sweep_speed.py            (the 41 x 41 feasibility map)
      python benchmarks/sweep_speed.py --robust   (also: the 20 x 20 robust certification of the recommended
                                                   servo design, designs/lugre_saturated.toml)

The map is the analysis map of tests/test_certificates.py's two-rule family
(pole placement per rule, relaxation wtg1996, direct backend), 41 x 41
points. Each executor is started, warmed up with a tiny sweep (the workers
import tsfuzzy), then timed best of 2; start-up is printed apart. Every map
is compared with the serial one, value for value. Goal: 2 processes <= 0.6x
serial. Needs the extra for the Dask row: pip install "tsfuzzy[distributed]".

``--robust`` is long: 400 saturated-loop certificates per executor (about
2.4 s of CPU each, the LMIs compiled once per worker; 0.4 to 5 s, the failing
points the most), over (mass, Fs) in
[0.5, 20] kg x [10, 40] N, the design's model options and its 100 V
actuator limit (``robust_certification(..., saturation=, setpoint_rate=,
velocity_bound=)``); ``--robust-n`` makes the grid smaller. ``--compile-once N`` prints only the
cost of one saturated robust point, its LMIs built per point (as
:func:`tsfuzzy.certify` does) against compiled once per process (as
``robust_certification`` does, :mod:`tsfuzzy.certificates.families.saturated.compiled`),
both on each of N x N points in turn, and whether the verdicts agree.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor

import control
import numpy as np

import tsfuzzy as tsf
from tsfuzzy import robust_certification
from _timing import best_of  # noqa: E402  (benchmarks/_timing.py, beside this script)

A1 = np.array([[2.0, -10.0], [1.0, 0.0]])
B1 = np.array([[1.0], [0.0]])


def half(x):
    return np.stack([np.full(np.shape(x)[:-1], 0.5)] * 2, axis=-1)


def family(a, b):
    return tsf.TSModel.from_matrices([A1, [[a, -10.0], [1.0, 0.0]]], [B1, [[b], [0.0]]], memberships=half)


def placed_gains(ts):
    return np.array([control.place(r.A, r.B, [-2.0, -3.0]) for r in ts.rules])




def executors():
    """(name, start-up seconds, executor, closer) for serial, 2 processes and Dask."""
    yield "serial", 0.0, None, lambda: None
    t0 = time.perf_counter()
    pool = ProcessPoolExecutor(2)
    tsf.sweep(abs, range(4), executor=pool, chunksize=1)
    yield "2 processes (ProcessPoolExecutor)", time.perf_counter() - t0, pool, pool.shutdown
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        print("(dask.distributed not installed: no Dask row; pip install 'tsfuzzy[distributed]')")
        return
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None)
    client = Client(cluster)
    tsf.sweep(abs, range(4), executor=client, chunksize=1)

    def close():
        client.close()
        cluster.close()

    yield "Dask LocalCluster (2 workers x 1 thread)", time.perf_counter() - t0, client, close


def compile_once_table(servo, K, n: int) -> None:
    """One saturated robust point, built per point (certify as before) vs compiled once per process, interleaved.

    The points are an n x n grid over the robust map's (mass, Fs) box; each point
    is certified both ways one after the other (so both see the same load on the
    machine), and verdict, bound and margin are compared.
    """
    from tsfuzzy.certificates.families.saturated.compiled import compiled_builds

    options = dict(output="x", saturation=100.0, explain=False)
    before = after = 0.0
    same_verdicts, worst_rel, worst_margin = True, 0.0, 0.0
    points = [(m, f) for m in np.linspace(0.5, 20.0, n) for f in np.linspace(10.0, 40.0, n)]
    with compiled_builds():  # the first compile of each structure, outside the timing
        tsf.certify(tsf.friction_disturbance_model(servo, setpoint_rate=0.045, velocity_bound="auto"), K, **options)
    for mass, fs in points:
        ts = tsf.friction_disturbance_model(tsf.Servo(tsf.LuGre.seed(Fs=float(fs)), servo.motor, mass=float(mass)),
                                            setpoint_rate=0.045, velocity_bound="auto")
        t0 = time.perf_counter()
        c0 = tsf.certify(ts, K, **options)
        t1 = time.perf_counter()
        with compiled_builds():
            c1 = tsf.certify(ts, K, **options)
        t2 = time.perf_counter()
        before, after = before + t1 - t0, after + t2 - t1
        same_verdicts &= c0.verified == c1.verified
        if c0.verified and c1.verified:
            b0, b1 = c0.bounds["outputs"]["x"], c1.bounds["outputs"]["x"]
            worst_rel = max(worst_rel, abs(b1 - b0) / b0)
        if c0.verified and c1.verified:
            worst_margin = max(worst_margin, abs(c1.verified_margin - c0.verified_margin))
    print(f"\none saturated robust point ({len(points)} points of the (mass, Fs) box, each both ways, interleaved)")
    print("| LMIs | seconds per point | ratio |")
    print("|---|---:|---:|")
    print(f"| built per point (certify) | {before / len(points):.3f} | 1.00x |")
    print(f"| compiled once per process (compiled_builds) | {after / len(points):.3f} | {after / before:.2f}x |")
    print(f"same verdicts: {'yes' if same_verdicts else 'NO'}; largest relative change of a certified bound "
          f"{worst_rel:.2g}, of its re-check margin {worst_margin:.2g}")


def table(title, rows):
    print(f"\n{title}")
    print("| executor | start-up (s) | sweep (s) | ratio to serial | same as serial |")
    print("|---|---:|---:|---:|---|")
    for name, start, sec, ratio, same in rows:
        print(f"| {name} | {start:.2f} | {sec:.2f} | {ratio:.2f}x | {same} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=41, help="map points per axis (default 41)")
    parser.add_argument("--robust", action="store_true", help="also the 20 x 20 robust certification")
    parser.add_argument("--robust-n", type=int, default=20, help="robust grid points per axis (default 20)")
    parser.add_argument("--compile-once", type=int, default=0, metavar="N",
                        help="only the per-point table: N x N saturated points built per point vs compiled once")
    args = parser.parse_args()
    if args.compile_once:
        servo = tsf.Servo.seed("lugre")
        model = tsf.friction_disturbance_model(servo, setpoint_rate=0.045, velocity_bound="auto")
        compile_once_table(servo, np.asarray(tsf.synthesize(model, output="x", saturation=100.0).gains),
                           args.compile_once)
        return
    xs, ys = np.linspace(-10, 30, args.n), np.linspace(0.2, 3, args.n)
    if args.robust:  # the recommended servo design: a saturated-loop synthesis on the friction-bounds model
        from pathlib import Path

        from tsfuzzy.design import load_design, run_design

        design = run_design(load_design(Path(__file__).resolve().parents[1] / "designs" / "lugre_saturated.toml"))
        servo, K = design.plant, np.asarray(design.gains)
        m = args.robust_n
        grid = {"mass": np.linspace(0.5, 20.0, m), "Fs": np.linspace(10.0, 40.0, m)}
        options = dict(saturation=100.0, setpoint_rate=0.045, velocity_bound="auto", explain=False)
    print(f"tsfuzzy {tsf.__version__}, {os.cpu_count()} cores; other jobs may share the machine "
          "(times are wall clock, best of 2)")
    map_rows, robust_rows, ref_map, ref_rob = [], [], None, None
    for name, start, ex, close in executors():
        try:
            sec, fmap = best_of(lambda: tsf.feasibility_map(family, xs, ys, "wtg1996", gains=placed_gains,
                                                            executor=ex), repeat=2)
            if ref_map is None:
                ref_map, serial_sec = fmap, sec
            same = (np.array_equal(fmap.verified, ref_map.verified)
                    and np.array_equal(fmap.margins, ref_map.margins, equal_nan=True))
            map_rows.append((name, start, sec, sec / serial_sec, "yes" if same else "NO"))
            if args.robust:
                sec, rmap = best_of(lambda: robust_certification(servo, K, grid, executor=ex, **options),
                                    repeat=1)
                if ref_rob is None:
                    ref_rob, rob_serial = rmap, sec
                same = (np.array_equal(rmap.verified, ref_rob.verified)
                        and np.array_equal(rmap.bounds, ref_rob.bounds, equal_nan=True))
                robust_rows.append((name, start, sec, sec / rob_serial, "yes" if same else "NO"))
        finally:
            close()
    table(f"feasibility map {args.n} x {args.n} (wtg1996 analysis, direct backend; "
          f"{int(ref_map.verified.sum())} of {ref_map.verified.size} certified)", map_rows)
    if args.robust:
        m = args.robust_n
        table(f"robust certification of designs/lugre_saturated.toml, {m} x {m} (mass 0.5-20 kg, Fs 10-40 N, "
              f"saturated loop; {int(ref_rob.verified.sum())} of {ref_rob.verified.size} certified; "
              f"serial {rob_serial / ref_rob.verified.size:.2f} s per point; one run each)", robust_rows)


if __name__ == "__main__":
    main()
