"""Where is the depth not monotonic in the force? A sweep of random parts of each kind.

For every kind of surface (convex, cylinder, concave, saddle) random parts are drawn:
curvatures uniform in 0-20 1/m with the signs of the kind, any heading, the 88 mm pad of the
``thesis-flat`` preset (R = 44 mm) with its Preston coefficient, 0.1 m/s. On each part
``depth_for_force`` is evaluated on a fine grid of forces from 0.1 to 80 N; the part is
*non-monotonic* where the depth falls anywhere on the grid by more than 1e-9 relative.

On every non-monotonic part the root choice of ``force_for_depth`` is checked against that
independent scan, for two targets in the multivalued range (between the first local maximum
of the depth and the minimum after it): the force returned must be the grid's first crossing
(every grid force below it removes less than the target), and ``solutions`` must match the
number of crossings the grid sees at least. On the monotonic parts ``solutions`` must be 1.

Run from the repository root (about a minute)::

    .venv/bin/python scripts/law_monotonicity.py [--parts 750] [--seed 11] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict, dataclass

import numpy as np

from teleosand.files.presets import load_preset
from teleosand.removal import depth_for_force, force_for_depth

KINDS = ("convex", "cylinder", "concave", "saddle")
SPEED = 0.1  # m/s; the depth scales with 1/speed, the shape of depth(force) does not
FORCES = np.linspace(0.1, 80.0, 16001)  # N, 5 mN steps
FALL = 1e-9  # relative fall of the depth that counts as non-monotonic


@dataclass
class KindResult:
    kind: str
    parts: int
    non_monotonic: int
    share_percent: float
    root_checks: int
    root_checks_failed: int
    roots_missed: int


def random_part(kind: str, rng: np.random.Generator) -> tuple[float, float, float]:
    """(k1, k2, heading) of one random part of ``kind``; curvatures 0-20 1/m in magnitude."""
    a, b = sorted(rng.uniform(0.0, 20.0, 2))
    heading = float(rng.uniform(0.0, 2.0 * math.pi))
    k1, k2 = {
        "convex": (b, a),
        "cylinder": (b, 0.0),
        "concave": (-a, -b),
        "saddle": (float(rng.uniform(0.0, 20.0)), -float(rng.uniform(0.0, 20.0))),
    }[kind]
    return float(k1), float(k2), heading


def crossings(depth: np.ndarray, target: float) -> int:
    """How many times the depth on the grid crosses ``target`` (starting below it)."""
    below = depth < target
    return int(np.count_nonzero(below[:-1] != below[1:])) + (0 if below[0] else 1)


def check_part(
    k1: float, k2: float, heading: float, law: dict, rng: np.random.Generator
) -> tuple[bool, int, int, int]:
    """(non-monotonic, root checks, failed root checks, roots missed) for one part."""
    depth = np.asarray(depth_for_force(FORCES, SPEED, k1, k2, heading, **law).depth)
    falls = np.flatnonzero(np.diff(depth) < -FALL * depth[1:])
    if falls.size == 0:
        target = float(rng.uniform(depth[0], depth[-1]))
        n = int(force_for_depth(target, SPEED, k1, k2, heading, **law).solutions)
        return False, 0, 0, int(n != 1)
    top = falls[0]  # the grid's first local maximum
    after = depth[top:]
    rises = np.flatnonzero(np.diff(after) > 0.0)
    bottom = top + (int(rises[0]) if rises.size else after.size - 1)
    checks = failed = mismatched = 0
    for frac in (0.5, 0.95):
        target = float(depth[bottom] + frac * (depth[top] - depth[bottom]))
        r = force_for_depth(target, SPEED, k1, k2, heading, **law)
        j = int(np.argmax(depth >= target))  # first grid force at or above the target
        step = FORCES[1] - FORCES[0]
        below = r.force - 1e-9 > FORCES
        ok = FORCES[j] - step <= r.force <= FORCES[j] + 1e-9 and bool(
            np.all(depth[below] < target * (1 + FALL))
        )
        checks += 1
        failed += int(not ok)
        # the law may see more roots than the grid (one above 80 N, or a hump narrower than
        # the grid's step); it must not see fewer
        mismatched += int(int(r.solutions) < crossings(depth, target))
    return True, checks, failed, mismatched


def sweep(parts: int, seed: int) -> list[KindResult]:
    preset = load_preset("thesis-flat")
    # Forces up to 80 N can compress the pad past its model bound on strongly curved parts: the
    # sweep studies the model's mathematics over the whole range, so those are flagged.
    law = {"sander": preset.sander, "preston": preset.preston, "beyond_model": "flag"}
    out = []
    for i, kind in enumerate(KINDS):
        rng = np.random.default_rng(seed + i)
        nm = checks = failed = mismatched = 0
        for _ in range(parts):
            k1, k2, heading = random_part(kind, rng)
            res = check_part(k1, k2, heading, law, rng)
            nm += int(res[0])
            checks += res[1]
            failed += res[2]
            mismatched += res[3]
        out.append(KindResult(kind, parts, nm, 100.0 * nm / parts, checks, failed, mismatched))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", type=int, default=750, help="random parts per kind")
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--json", metavar="FILE", help="also write the table as JSON")
    args = parser.parse_args()
    rows = sweep(args.parts, args.seed)
    head = f"{'kind':<10}{'parts':>7}{'non-monotonic':>15}{'share':>8}"
    print(head + f"{'root checks':>13}{'failed':>8}{'roots missed':>18}")
    for r in rows:
        print(
            f"{r.kind:<10}{r.parts:>7}{r.non_monotonic:>15}{r.share_percent:>7.1f}%"
            f"{r.root_checks:>13}{r.root_checks_failed:>8}{r.roots_missed:>18}"
        )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump([asdict(r) for r in rows], fh, indent=2)


if __name__ == "__main__":
    main()
