"""The bound law gives the free functions' results and errors, on its fast path and off it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from teleosand.errors import InvalidParameterError, ModelValidityError, TeleosandError
from teleosand.removal import (
    BoundLaw,
    ContactCase,
    EllipticSpeed,
    LawResult,
    Sander,
    depth_for_force,
    force_for_depth,
)

KP = 1.362e-9
PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)

# (k1, k2) ranges, 1/m, of each kind of surface
KINDS = {
    "flat": ((0.0, 0.0), (0.0, 0.0)),
    "convex": ((0.5, 40.0), (0.1, 1.0)),  # k2 = fraction of k1
    "cylinder": ((0.5, 40.0), (0.0, 0.0)),
    "saddle": ((0.5, 20.0), (-1.0, -0.05)),
    "concave": ((-20.0, -0.5), (1.0, 3.0)),  # k2 = k1 * factor (more curved)
}


def _points(kind: str, n: int, seed: int) -> list[tuple[float, float, float, float]]:
    """(speed, k1, k2, heading): Python floats of one surface kind."""
    rng = np.random.default_rng(seed)
    (a1, b1), (a2, b2) = KINDS[kind]
    out = []
    for _ in range(n):
        k1 = float(rng.uniform(a1, b1))
        factor = float(rng.uniform(a2, b2))
        k2 = k1 * factor if kind in ("convex", "concave") else factor
        if kind == "cylinder":
            k2 = 0.0
        out.append((float(rng.uniform(0.01, 0.3)), k1, k2, float(rng.uniform(-4.0, 4.0))))
    return out


def _forces(n: int, seed: int) -> list[float]:
    # forces from the onset of contact to the full pad (and beyond the model: flagged)
    return [
        float(f) for f in np.geomspace(0.05, 400.0, n)[np.random.default_rng(seed).permutation(n)]
    ]


# The thesis's width is defined on convex parts only (the law refuses it elsewhere).
_WIDTHS = [(k, "exact") for k in KINDS] + [
    (k, "thesis") for k in KINDS if k not in ("saddle", "concave")
]


@pytest.mark.parametrize(("kind", "width"), _WIDTHS)
def test_fast_path_equals_general_path_in_every_case(kind: str, width: str) -> None:
    law = BoundLaw(PAD, KP, width=width, beyond_model="flag")  # type: ignore[arg-type]
    seen = set()
    for (v, k1, k2, psi), f in zip(_points(kind, 60, 1), _forces(60, 2), strict=True):
        fwd = law.depth_for_force(f, v, k1, k2, psi)
        # the general scalar path (numpy floats) and the array path
        slow = law.depth_for_force(np.float64(f), np.float64(v), np.float64(k1), k2, psi)
        many = law.depth_for_force(np.array([f, f]), v, k1, k2, psi)
        free = depth_for_force(
            f, v, k1, k2, psi, sander=PAD, preston=KP, width=width, beyond_model="flag"
        )  # type: ignore[arg-type]
        assert fwd == slow == free
        assert (fwd.depth, fwd.width, fwd.compression) == (
            float(many.depth[0]),  # type: ignore[index]
            float(many.width[0]),  # type: ignore[index]
            float(many.compression[0]),  # type: ignore[index]
        )
        assert int(many.case[0]) == fwd.case  # type: ignore[index]
        seen.add(fwd.case)
        if not math.isfinite(fwd.depth):
            continue
        inv = law.force_for_depth(fwd.depth, v, k1, k2, psi)
        assert inv == law.force_for_depth(np.float64(fwd.depth), v, k1, k2, np.float64(psi))
        assert inv == force_for_depth(
            fwd.depth, v, k1, k2, psi, sander=PAD, preston=KP, width=width, beyond_model="flag"
        )  # type: ignore[arg-type]
    if kind == "flat":
        assert seen == {ContactCase.FLAT}
    else:
        every = {ContactCase.PARTIALLY_CONSTRAINED, ContactCase.FULLY_CONSTRAINED}
        if kind == "convex":
            every.add(ContactCase.UNCONSTRAINED)
        assert every <= seen, seen


def test_other_speed_models_and_ints_take_the_general_path() -> None:
    law = BoundLaw(PAD, KP, speed_model=EllipticSpeed())
    r = law.force_for_depth(10e-6, 0.1, 2.0, 1.33, 0.3)
    assert r == force_for_depth(
        10e-6, 0.1, 2.0, 1.33, 0.3, sander=PAD, preston=KP, speed_model=EllipticSpeed()
    )
    plain = BoundLaw(PAD, KP)
    assert plain.depth_for_force(20, 1, 2, 1, 0) == plain.depth_for_force(20.0, 1.0, 2.0, 1.0, 0.0)


def test_tiny_curvatures_snap_to_zero_as_in_the_checks() -> None:
    law = BoundLaw(PAD, KP)
    assert law.depth_for_force(10.0, 0.1, 5e-10, -5e-10) == law.depth_for_force(10.0, 0.1, 0.0, 0.0)


BAD: list[dict[str, Any]] = [
    {"value": -1e-6},
    {"value": math.nan},
    {"value": math.inf},
    {"speed": -0.1},
    {"speed": math.nan},
    {"k1": math.nan},
    {"k2": math.inf},
    {"k1": 1.0, "k2": 2.0},
    {"heading": math.nan},
    {"heading": -math.inf},
]


def _error(call: Any) -> tuple[type[BaseException], str]:
    with pytest.raises(TeleosandError) as err:
        call()
    return type(err.value), str(err.value)


@pytest.mark.parametrize("bad", BAD)
@pytest.mark.parametrize("given", ["depth", "force"])
def test_same_errors_as_the_free_functions(given: str, bad: dict[str, Any]) -> None:
    args = {"value": 10e-6 if given == "depth" else 10.0, "speed": 0.1, "k1": 2.0, "k2": 1.33}
    args["heading"] = 0.5
    args.update(bad)
    pos = (args["value"], args["speed"], args["k1"], args["k2"], args["heading"])
    law = BoundLaw(PAD, KP)
    bound = law.force_for_depth if given == "depth" else law.depth_for_force
    free = force_for_depth if given == "depth" else depth_for_force
    expected = _error(lambda: free(*(np.float64(x) for x in pos), sander=PAD, preston=KP))
    assert _error(lambda: bound(*pos)) == expected


@pytest.mark.parametrize(
    "as_number",
    [int, np.float64, np.float32, np.int64, np.array],
    ids=["int", "float64", "float32", "int64", "0-d array"],
)
def test_numbers_of_any_type_give_the_float_result(as_number: Any) -> None:
    """The fast path takes what numba converts to a float; the result is that of the same
    values as Python floats, and a Python float."""
    law = BoundLaw(PAD, KP)
    values = (2.0, 1.0, 3.0) if as_number in (int, np.int64) else (0.7, 0.3, 2.5)
    k1, k2, heading = values
    for given, depth in (("depth", 10e-6), ("force", 18.5)):
        call = law.force_for_depth if given == "depth" else law.depth_for_force
        expected = call(depth, 0.1, k1, k2, heading)
        typed = (as_number(k1), as_number(k2), as_number(heading))
        if as_number is np.float32:  # rounded to single precision first
            expected = call(depth, 0.1, *(float(np.float32(v)) for v in values))
        result = call(depth, 0.1, *typed)
        assert result == expected
        assert type(result.force) is float
        assert type(result.width) is float


def test_beyond_the_model_raises_or_flags_like_the_free_functions() -> None:
    with pytest.raises(ModelValidityError) as bound:
        BoundLaw(PAD, KP).depth_for_force(1e5, 0.1, 2.0, 1.33)
    with pytest.raises(ModelValidityError) as free:
        depth_for_force(1e5, 0.1, 2.0, 1.33, sander=PAD, preston=KP)
    assert str(bound.value) == str(free.value)
    r = BoundLaw(PAD, KP, beyond_model="flag").depth_for_force(1e5, 0.1, 2.0, 1.33)
    assert isinstance(r, LawResult)
    assert r.within_model is False


def test_thesis_width_refuses_saddles_per_call_and_bad_settings_at_construction() -> None:
    law = BoundLaw(PAD, KP, width="thesis")
    with pytest.raises(InvalidParameterError, match=r"^width"):
        law.force_for_depth(10e-6, 0.1, 2.0, -1.0)
    with pytest.raises(InvalidParameterError, match=r"^width"):
        BoundLaw(PAD, KP, width="wide")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match=r"^beyond_model"):
        BoundLaw(PAD, KP, beyond_model="clip")  # type: ignore[arg-type]
    with pytest.raises(TeleosandError):
        BoundLaw(PAD, -1.0)
    with pytest.raises(InvalidParameterError, match=r"^sander"):
        BoundLaw("pad", KP)  # type: ignore[arg-type]


def test_the_parallel_batch_equals_the_serial_one_bit_for_bit() -> None:
    import numba

    from teleosand.removal import _kernels

    rng = np.random.default_rng(3)
    n = 4000
    k = np.sort(rng.uniform(-20.0, 20.0, (n, 2)), axis=1)[:, ::-1]
    k[: n // 8] = 0.0
    k1, k2 = k[:, 0].copy(), k[:, 1].copy()
    heading = rng.uniform(0.0, 2.0 * np.pi, n)
    args = (PAD.pad_radius, PAD.stiffness, _kernels.WIDTH_EXACT, _kernels.NO_WEIGHTS)
    for from_force, value in ((False, rng.uniform(0.0, 2e3, n)), (True, rng.uniform(0, 80, n))):
        serial = _kernels.law_many(value, k1, k2, heading, *args, from_force)
        before = numba.get_num_threads()
        try:
            for threads in sorted({1, before}):
                numba.set_num_threads(threads)
                par = _kernels.law_many_parallel(value, k1, k2, heading, *args, from_force)
                for a, b in zip(serial, par, strict=True):
                    assert a.dtype == b.dtype
                    assert a.tobytes() == b.tobytes()
        finally:
            numba.set_num_threads(before)
