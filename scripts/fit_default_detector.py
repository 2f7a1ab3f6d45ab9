"""Fit the package's default stationary detector and write it as package data.

The thesis fitted its two-component Gaussian mixture (sec. 5.2, Fig. 5.2) to speeds recorded
from operators, which are not published. This script fits the same mixture to a synthetic
operator recording whose pauses and reversals are known:
``teleosand.control.recording.synthetic_operator_recording`` (300 s at 1 kHz, seed 0, the
ch. 5 profile of 0.18 m/s and 0.18 m/s^2, strokes of +-0.1 m, 0.5 mm/s of velocity
measurement noise on each axis), subsampled to 100 Hz for the fit. Re-fit on a real recording
with ``teleosand fit-stationary SPEEDS.csv``.

Run from the repository root::

    .venv/bin/python scripts/fit_default_detector.py
"""

from __future__ import annotations

from pathlib import Path

from teleosand.control.detector import fit_stationary_detector
from teleosand.control.recording import synthetic_operator_recording

OUT = Path(__file__).resolve().parents[1] / "src/teleosand/control/default_detector.json"


def main() -> None:
    rec = synthetic_operator_recording(300.0, seed=0)
    speeds = rec.speed[::10]  # 100 Hz: neighbouring 1 kHz samples add no information
    detector = fit_stationary_detector(
        speeds,
        seed=0,
        source="synthetic operator recording (scripts/fit_default_detector.py): 300 s, "
        "seed 0, ch. 5 profile, 0.5 mm/s noise, 100 Hz",
    )
    OUT.write_text(detector.to_json() + "\n", encoding="utf-8")
    print(f"wrote {OUT}")
    print(detector)
    print(f"crossover speed {detector.crossover_speed() * 1e3:.3f} mm/s")


if __name__ == "__main__":
    main()
