"""Time each lab fit on the shipped synthetic data (prints; asserts nothing).

    python benchmarks/identification_fits.py
"""

from __future__ import annotations

import time
from importlib import resources
from pathlib import Path

from granucol.cases import load_case
from granucol.identification import cap, elastic, failure, friction, hardening, weight_volume
from granucol.identification.tables import read_table

DATA = Path(str(resources.files("granucol.identification").joinpath("data")))


def timed(label: str, fn, repeat: int = 3) -> None:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    print(f"{label:<40} {best * 1e3:9.1f} ms")


def main() -> None:
    timed("friction (80 readings)", lambda: friction.load_friction(DATA / "friction.csv", 37.5))
    timed("oedometer (10 samples)", lambda: elastic.load_oedometer(DATA / "oedometer.csv"))
    timed("triaxial (3 tests)", lambda: elastic.load_triaxial(DATA / "triaxial.csv"))
    timed("failure (8 tests)", lambda: failure.load_failure(DATA / "failure.csv"))
    timed("flowmeter (301 rows, 200 bootstrap)",
          lambda: hardening.load_flowmeter(DATA / "flowmeter.csv"))
    timed("weight-volume (10 fills)",
          lambda: weight_volume.load_weight_volume(DATA / "weight_volume.csv"))
    table = read_table(DATA / "oedometer.csv", elastic.OEDOMETER_COLUMNS)
    fixed = cap.ElasticPlastic.from_case(load_case("alumina-pmma"))
    timed("cap calibration W, D (driver in the fit)", lambda: cap.calibrate_cap(table, fixed), 1)


if __name__ == "__main__":
    main()
