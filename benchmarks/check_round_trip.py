"""Round trip of issue 4: rig-like files -> detect -> identify -> map, against the truth.

A simulated idealized-brake record (0.2 rad/s, 9 bar) is written as the rig records it
(strain channel with a strain-to-angle factor, pad acceleration, pressure, speed; 1 % noise)
to CSV and TDMS; each file is read back through its channel map, the torsion rate derived
by the filtered derivative, creep-groan events detected, the bristle law identified from a
0.5 s window starting at a detected stick onset, and the map of the identified model
compared cell by cell with the map of the true parameters.

Usage: ``python benchmarks/check_round_trip.py [--n 24]``
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

import creepgroan as cg
from creepgroan.analysis.maps import MapGrid, creep_groan_map
from creepgroan.identify.bristle import identify_bristle
from creepgroan.io.measurements import read_measurement
from creepgroan.io.synthetic import write_rig_recording
from creepgroan.signals.derivative import torsion_rate
from creepgroan.signals.events import detect


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=24)
    args = ap.parse_args()
    truth = cg.load_preset("idealized-brake")
    ds = cg.simulate(truth, 0.8, speed=0.2, pressure=9.0)
    grid = MapGrid.linspace((0.05, 1.0, args.n), (0.0, 12.0, args.n), "pressure")
    true_map = creep_groan_map(truth, grid)
    with tempfile.TemporaryDirectory() as tmp:
        rec = write_rig_recording(ds, tmp, formats=("csv", "tdms"), noise=0.01, seed=1)
        for fmt, path in rec.files.items():
            t = time.perf_counter()
            m = read_measurement(path, rec.channel_map)
            if "torsion_rate" not in m:
                m["torsion_rate"] = torsion_rate(m)
            det = detect(m)
            onsets = det.transition_time[det.transition_kind == "slip->stick"]
            t0 = float(onsets[onsets > 0.2][0])
            window = (t0, t0 + 0.5)
            start = truth.at(speed=0.2, pressure=9.0)
            res = identify_bristle(m, start, method="de", seed=0, window=window, workers=2)
            ident = res.to_model()
            ident_map = creep_groan_map(ident, grid)
            agree = float(np.mean(ident_map.region.values == true_map.region.values))
            f_true = truth.friction
            f_id = ident.friction
            print(
                f"{fmt}: {len(det.events)} groan event(s), "
                f"{det.events[0].frequency:.2f} Hz; window {window[0]:.4f}-{window[1]:.4f} s; "
                f"mu_d {f_id.mu_dynamic / f_true.mu_dynamic - 1:+.2%}, "
                f"mu_s-mu_d {(f_id.mu_static - f_id.mu_dynamic) / 0.009 - 1:+.2%}, "
                f"v_s {f_id.stribeck_velocity / f_true.stribeck_velocity - 1:+.2%}; "
                f"map cells equal to the true map: {agree:.1%} "
                f"({time.perf_counter() - t:.0f} s)"
            )


if __name__ == "__main__":
    main()
