"""What this machine gives a Taichi CPU program: memory bandwidth, thread scaling, launch cost.

The drop scene's figures (issue 7) are bounded by the machine as much as by the code. This
script measures the limits that matter for them, each in its own process (Taichi fixes
the thread count at ``ti.init``), and prints medians:

* **bandwidth** — a kernel that reads and writes a 72 MB field of 3×3 float64 blocks (like
  the system matrix, 15 MB at N = 128, which every CG iteration reads once) [GB/s], on one
  and on two threads: whether one core already saturates the memory;
* **long kernel** — a compute-bound loop of about 10 ms on one and two threads [ms]: whether
  the second core is there at all;
* **short kernel** — the same loop cut to about 1 ms, launched after a serial kernel as the
  step loop does (a serial CG launch, then the parallel force loops) [ms]: what a second
  thread brings to a kernel of the length the step is made of;
* **launch** — a 16-element loop launched as a parallel loop and as a serial one on one
  thread [µs]: the cost of handing a parallel loop to Taichi's thread pool (its master
  thread waits while a worker runs the loop, even with one thread);
* **call** — the same loop as a method of a ``@ti.data_oriented`` class taking two fields
  and a scalar, as the step's kernels are called, with Taichi's own argument handling and
  with ``app.launch_cache`` [µs]: the Python cost of a launch;
* **working set** — a serial kernel scaling one float64 field into another, the two
  together 2 to 32 MB, again and again, on one thread [GB/s read and written]: how much data
  a CG iteration may stream before it runs at memory speed instead of cache speed (the drop
  scene's CG reads about 5 MB an iteration at N = 64, about 20 MB at N = 128).

    .venv/bin/python benchmarks/machine.py [--repeat 30]
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time


def _median_s(ti, run, repeat: int, before=None) -> float:
    """Median wall time of ``run()`` [s] over ``repeat`` launches (``before()`` untimed)."""
    run()
    ti.sync()
    times = []
    for _ in range(repeat):
        if before is not None:
            before()
        t = time.perf_counter()
        run()
        ti.sync()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def _measure(threads: int, what: str, repeat: int) -> float | dict:
    """The figure ``what`` in this process, Taichi on ``threads`` CPU threads."""
    import taichi as ti

    ti.init(arch=ti.cpu, cpu_max_num_threads=threads, default_fp=ti.f64, log_level=ti.WARN,
            offline_cache=False)
    if what == "bandwidth":
        n = 1_000_000
        a = ti.Matrix.field(3, 3, ti.f64, n)
        b = ti.Matrix.field(3, 3, ti.f64, n)

        @ti.kernel
        def copy():
            for i in range(n):
                b[i] = 1.0001 * a[i]

        return 2 * 72 * n / _median_s(ti, copy, repeat) / 1e9  # [GB/s]
    if what == "working-set":
        sizes = (2, 4, 8, 12, 16, 24, 32)  # [MB], the two halves together
        src = ti.field(ti.f64, sizes[-1] * 2**16)
        dst = ti.field(ti.f64, sizes[-1] * 2**16)
        src.fill(1.0)
        out = {}

        @ti.kernel
        def scale(m: ti.i32):
            ti.loop_config(serialize=True)
            for i in range(m):
                dst[i] = 1.0001 * src[i]

        for mb in sizes:
            m = mb * 2**16  # float64 values in each half
            out[str(mb)] = 16 * m / _median_s(ti, lambda m=m: scale(m), repeat) / 1e9  # [GB/s]
        return out
    if what in ("long", "short"):
        n, inner = 4096, (300 if what == "long" else 30)
        a = ti.field(ti.f64, n)
        b = ti.field(ti.f64, n)

        @ti.kernel
        def work():
            for i in range(n):
                s = 0.0
                for j in range(inner):
                    s += ti.sin(a[i] + j * 0.001)
                b[i] = s

        @ti.kernel
        def serial(m: ti.i32):
            ti.loop_config(serialize=True)
            for i in range(m):
                b[i % n] += ti.sin(a[i % n])

        before = (lambda: serial(20000)) if what == "short" else None
        return 1e3 * _median_s(ti, work, repeat, before)  # [ms]
    n = 16
    a = ti.field(ti.f64, n)
    if what == "call":
        b = ti.field(ti.f64, n)

        @ti.data_oriented
        class Owner:
            def __init__(self):
                self.c = ti.field(ti.f64, n)

            @ti.kernel
            def step(self, x: ti.template(), y: ti.template(), s: ti.f64):
                for i in range(n):
                    x[i] += s * y[i] + self.c[i]

        owner = Owner()
        plain = 1e6 * _median_s(ti, lambda: owner.step(a, b, 0.5), repeat)
        from app.launch_cache import cache_kernel_launches

        cache_kernel_launches()
        return {"taichi": plain, "cached": 1e6 * _median_s(ti, lambda: owner.step(a, b, 0.5),
                                                           repeat)}

    @ti.kernel
    def parallel():
        for i in range(n):
            a[i] += 1.0

    @ti.kernel
    def serialised():
        ti.loop_config(serialize=True)
        for i in range(n):
            a[i] += 1.0

    return {"parallel": 1e6 * _median_s(ti, parallel, repeat),  # [µs]
            "serial": 1e6 * _median_s(ti, serialised, repeat)}


def probe(threads: int, what: str, repeat: int) -> float | dict:
    """One measurement in a fresh process (this script with ``--probe``); its figure."""
    cmd = [sys.executable, __file__, "--probe", str(threads), what, "--repeat", str(repeat)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise SystemExit(f"machine.py: the {what} probe failed: {tail}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30, help="timed launches per figure")
    parser.add_argument("--probe", nargs=2, metavar=("THREADS", "WHAT"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    if args.probe:
        print(json.dumps(_measure(int(args.probe[0]), args.probe[1], args.repeat)))
        return
    print(f"machine: {platform.node()} {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs, medians of {args.repeat} launches")
    bw = [probe(t, "bandwidth", args.repeat) for t in (1, 2)]
    long_ = [probe(t, "long", args.repeat) for t in (1, 2)]
    short = [probe(t, "short", args.repeat) for t in (1, 2)]
    launch = probe(1, "launch", max(args.repeat, 200))
    call = probe(1, "call", max(args.repeat, 200))
    sets = probe(1, "working-set", args.repeat)
    print(f"  bandwidth      {bw[0]:7.1f} GB/s one thread, {bw[1]:7.1f} two "
          f"({bw[1] / bw[0]:.2f}×)")
    print(f"  long kernel    {long_[0]:7.2f} ms one thread, {long_[1]:7.2f} two "
          f"({long_[0] / long_[1]:.2f}× faster)")
    print(f"  short kernel   {short[0]:7.2f} ms one thread, {short[1]:7.2f} two "
          f"({short[0] / short[1]:.2f}× faster), after a serial kernel")
    print(f"  launch         {launch['parallel']:7.1f} µs parallel loop, "
          f"{launch['serial']:.1f} serial (one thread, 16 elements)")
    print(f"  call           {call['taichi']:7.1f} µs a data-oriented kernel (2 fields, 1 "
          f"scalar), {call['cached']:.1f} with app.launch_cache")
    print("  working set    " + ", ".join(f"{mb} MB {gbs:.1f}" for mb, gbs in sets.items())
          + " GB/s (one thread, one field scaled into another again and again)")


if __name__ == "__main__":
    main()
