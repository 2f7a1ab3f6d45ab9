"""Latency of the force-for-depth law: scalar calls per contact case, and a 1e6-point batch.

Each scalar case is timed three ways in the same run: the bound law (:class:`BoundLaw`, built
once, as the controller holds it), the free function ``force_for_depth`` (which binds the law
on every call) and the thesis's method (sec. 3.6, Fig. 3.7): closed
forms for the flat, unconstrained and fully constrained cases and, for the partially
constrained case, a bounded scalar minimisation of the depth error (eq. 3.49, xatol 1e-6 m as
in the thesis). It is written here from the thesis's equations.

With the pad's free rotation (:class:`PadRotationSpeed`, whose speed varies over the pad) the
bound law runs compiled; its baseline is the same law integrated point by point in Python,
which is what it cost before and what a model without a radial series still costs.

Run: ``.venv/bin/python benchmarks/bench_law.py [--json]``.
"""

from __future__ import annotations

import argparse
import math
import platform
import time
from collections.abc import Callable

import numba
import numpy as np
from scipy.optimize import minimize_scalar

from _report import add_json_option, write_json
from teleosand.removal import BoundLaw, ContactCase, PadRotationSpeed, Sander, force_for_depth

PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
FLAT_PAD = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
KP = 1.362e-9

# (pad, depth m, speed m/s, k1, k2, heading) chosen to land in each case
CASES = {
    "flat": (FLAT_PAD, 10e-6, 0.1, 0.0, 0.0, 0.0),
    "unconstrained": (PAD, 10e-6, 0.05, 2.0, 1.33, math.pi / 2),
    "fully_constrained": (PAD, 13e-6, 0.3, 0.885, 0.59, math.pi / 2),
    "partially_constrained": (PAD, 12e-6, 0.12, 1.328, 0.855, 0.7),
}


# the thesis's sander with Poiree et al.'s ratio of pad to orbit speed (211 / 5946 rpm)
PAD_ROTATION = PadRotationSpeed(350.0 * 211 / 5946)
SPLIT = (PAD, 5e-6, 0.1, 10.0, -3.0, 0.7)  # a saddle: the contact can split


class PythonPadRotation(PadRotationSpeed):
    """The pad's rotation without its radial series: the law integrates it in Python."""

    def radial_weights(self, sander: Sander) -> None:
        return None


def thesis_method(h: float, v: float, k1: float, k2: float, phi: float, pad: Sander) -> float:
    """Force by the thesis's flowchart (Fig. 3.7), partial case by eq. 3.49."""
    R, s, ev = pad.pad_radius, pad.stiffness, pad.eccentricity * pad.orbital_speed
    flat = 2 * h * R * v / (ev * KP)
    if k1 == 0 and k2 == 0:
        return flat
    ws = 2 * np.sqrt(2 * (np.sin(phi) ** 2 / k2 + np.cos(phi) ** 2 / k1))
    d = (h * ws * v * np.sqrt(k1 * k2) / (ev * s * np.pi * KP)) ** (2 / 3)
    if np.sqrt(2 * d / k2) <= R:
        return float(s * np.pi * d**2 / np.sqrt(k1 * k2))
    d = flat / (s * np.pi * R**2) + R**2 * (k1 + k2) / 8
    if np.sqrt(2 * d / k1) >= R:
        return flat

    def force(d: float) -> float:
        th = np.arctan(np.sqrt((R**2 * k2 - 2 * d) / (2 * d - R**2 * k1)))
        return float(
            4
            * s
            * (
                d**2
                / (2 * np.sqrt(k1 * k2))
                * (np.pi / 2 - np.arctan(np.sqrt(k1 / k2) * np.tan(th)))
                + d * R**2 * th / 2
                - R**4 / 16 * k2 * (th + np.sin(2 * th) / 2)
                - R**4 / 16 * k1 * (th - np.sin(2 * th) / 2)
            )
        )

    def error(d: float) -> float:
        return float(np.abs(h - ev * force(d) * KP / (min(2 * R, np.sqrt(d) * ws) * v)))

    res = minimize_scalar(
        error, bounds=(R**2 * k2 / 2, R**2 * k1 / 2), method="bounded", options={"xatol": 1e-6}
    )
    return force(float(res.x))


def per_call_us(fn: Callable[[], object], *, seconds: float = 0.4) -> float:
    """Median over repeats of the mean time per call, microseconds."""
    fn()
    n = 1
    while True:
        t = time.perf_counter()
        for _ in range(n):
            fn()
        if time.perf_counter() - t > 0.02:
            break
        n *= 2
    repeats = []
    deadline = time.perf_counter() + seconds
    while time.perf_counter() < deadline or len(repeats) < 5:
        t = time.perf_counter()
        for _ in range(n):
            fn()
        repeats.append((time.perf_counter() - t) / n * 1e6)
    return float(np.median(repeats))


def mixed_batch(n: int, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """Random points over every shape class and case (curvatures -20..20 1/m)."""
    k = np.sort(rng.uniform(-20, 20, (n, 2)), axis=1)[:, ::-1]
    k[: n // 8] = 0.0  # some flat
    k[n // 8 : n // 2] = np.abs(k[n // 8 : n // 2]) / 10  # many gently convex
    k = np.sort(k, axis=1)[:, ::-1]
    return (
        rng.uniform(1e-6, 20e-6, n),
        rng.uniform(0.01, 0.3, n),
        k[:, 0].copy(),
        k[:, 1].copy(),
        rng.uniform(0, 2 * np.pi, n),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_json_option(parser)
    parser.add_argument("--batch", type=int, default=1_000_000, help="batch size")
    args = parser.parse_args()

    scalar: dict[str, dict[str, object]] = {}
    for name, (pad, h, v, k1, k2, phi) in CASES.items():
        case = force_for_depth(h, v, k1, k2, phi, sander=pad, preston=KP).case
        if not (isinstance(case, ContactCase) and case.name.lower() == name):
            raise RuntimeError(f"benchmark point {name} lands in {case}")
        law = BoundLaw(pad, KP)
        bound = per_call_us(lambda law=law, h=h, v=v, k1=k1, k2=k2, phi=phi: law.force_for_depth(
            h, v, k1, k2, phi))  # fmt: skip
        free = per_call_us(
            lambda pad=pad, h=h, v=v, k1=k1, k2=k2, phi=phi: force_for_depth(
                h, v, k1, k2, phi, sander=pad, preston=KP
            )
        )
        base = per_call_us(
            lambda pad=pad, h=h, v=v, k1=k1, k2=k2, phi=phi: thesis_method(h, v, k1, k2, phi, pad)
        )
        scalar[name] = {
            "bound_us": round(bound, 3),
            "free_us": round(free, 3),
            "thesis_method_us": round(base, 3),
            "bound_speedup": round(base / bound, 1),
            "free_speedup": round(base / free, 1),
            "bound_vs_free": round(free / bound, 2),
        }

    rotation: dict[str, dict[str, object]] = {}
    for name, (pad, h, v, k1, k2, phi) in {**CASES, "split_contact": SPLIT}.items():
        compiled = BoundLaw(pad, KP, speed_model=PAD_ROTATION)
        python = BoundLaw(pad, KP, speed_model=PythonPadRotation(PAD_ROTATION.pad_speed))
        point = (h, v, k1, k2, phi)
        fast = per_call_us(lambda law=compiled, p=point: law.force_for_depth(*p))
        slow = per_call_us(lambda law=python, p=point: law.force_for_depth(*p), seconds=0.2)
        rotation[name] = {
            "bound_us": round(fast, 2),
            "python_us": round(slow, 1),
            "speedup": round(slow / fast, 1),
        }

    rng = np.random.default_rng(0)
    batch = mixed_batch(args.batch, rng)
    # The mixed batch reaches beyond the pad model's compression bound on some concave parts
    # and saddles; the benchmark times the law there too, so it flags them, never refuses.
    force_for_depth(*(b[:10] for b in batch), sander=PAD, preston=KP, beyond_model="flag")
    force_for_depth(*(b[:30_000] for b in batch), sander=PAD, preston=KP, beyond_model="flag")
    threads: dict[str, float] = {}
    results = []
    for n_threads in sorted({1, 2, numba.config.NUMBA_NUM_THREADS}):
        numba.set_num_threads(n_threads)
        t = time.perf_counter()
        result = force_for_depth(*batch, sander=PAD, preston=KP, beyond_model="flag")
        threads[str(n_threads)] = round(time.perf_counter() - t, 3)
        results.append(result)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    same = all(
        np.array_equal(getattr(r, f), getattr(results[0], f))
        for r in results
        for f in ("force", "width", "compression", "case", "solutions")
    )
    batch_s = min(threads.values())
    counts = {
        ContactCase(int(c)).name.lower(): int(np.sum(result.case == c))
        for c in np.unique(result.case)
    }
    assert np.all(np.isfinite(result.force))

    figures = {
        "machine": f"{platform.machine()} {platform.python_version()}",
        "scalar_call": scalar,
        "pad_rotation_scalar_call": rotation,
        "batch": {
            "points": args.batch,
            "seconds": round(batch_s, 3),
            "seconds_by_threads": threads,
            "same_results_for_every_thread_count": same,
            "us_per_point": round(batch_s / args.batch * 1e6, 3),
            "cases": counts,
        },
        "targets": {
            "bound_scalar_us_max": 1.5,
            "partial_bound_speedup_min": 30.0,
            "batch_s_max": 0.5,
            "pad_rotation_us_max": 20.0,
        },
        "met": {
            "bound_scalar": all(float(str(v["bound_us"])) <= 1.5 for v in scalar.values()),
            "partial_speedup": float(str(scalar["partially_constrained"]["bound_speedup"])) >= 30.0,
            "batch": batch_s <= 0.5,
            "pad_rotation": all(float(str(v["bound_us"])) <= 20.0 for v in rotation.values()),
        },
    }
    if args.json:
        write_json(figures, args.json)
        if args.json == "-":
            return
    print(f"{'case':24s} {'bound':>10s} {'free':>10s} {'thesis':>10s} {'bound/thesis':>13s}"
          f" {'free/thesis':>12s}")  # fmt: skip
    for name, row in scalar.items():
        print(
            f"{name:24s} {row['bound_us']:>7} us {row['free_us']:>7} us "
            f"{row['thesis_method_us']:>7} us {row['bound_speedup']:>12}x "
            f"{row['free_speedup']:>11}x"
        )
    print(f"{'with the pad rotating':24s} {'bound':>10s} {'python':>10s} {'python/bound':>13s}")
    for name, row in rotation.items():
        print(f"{name:24s} {row['bound_us']:>7} us {row['python_us']:>7} us {row['speedup']:>12}x")
    print(f"threads: {threads} s; same results for every thread count: {same}")
    print(
        f"batch of {args.batch:,} mixed points: {batch_s:.3f} s "
        f"({figures['batch']['us_per_point']} us/point); cases {counts}"
    )


if __name__ == "__main__":
    main()
