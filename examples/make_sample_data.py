"""Write the sample files under ``examples/data/`` from the synthetic rig.

Every file is a simulation of a preset written as a test rig would record it
(:mod:`creepgroan.io.synthetic`: the rig's channel names and units, seeded white noise of
1 %), so the commands of the README run on files a new user has:

* ``rig.csv``, ``rig.tdms``, ``channels.toml``: the idealized brake rig (preset
  ``idealized-brake``) at 0.2 rad/s and 9 bar, 0.6 s at 4 kHz: torsion as a strain gauge
  signal, pad acceleration in g, motor speed in rpm, pressure in bar (the TDMS file stores
  the strain as int16 ADC counts with an NI scaling); the channel map says which is what.
* ``rig.mat``: the same recording read through the channel map, as MATLAB variables
  (canonical names, SI units, a ``units`` struct).
* ``ramp-0.2.csv``, ``ramp-0.3.csv``: pressure ramps 1 -> 7 -> 1 bar
  (4 s each way) at 0.2 and 0.3 rad/s with the ramp experiment's load ripple, kept at
  1 kHz, the rig's channels but the pad acceleration (channel map ``ramp-channels.toml``):
  creep groan sets in on the way up and stops on the way down at a lower pressure
  (thesis 4.2, the hysteresis of region II; the fast ramps delay the onset);
  together the input of ``creepgroan map-experimental`` (thesis 5.4).
* ``hammer.uff``: a hammer-test mobility of the pad of the real brake (UFF dataset 58, 2.5 Hz
  lines to 2.5 kHz, 2 % complex noise, with coherence) from the four pad modes of preset
  ``real-brake`` (thesis Eq. 5.23).
* ``idealized-brake-points.csv``, ``real-brake-points.csv`` (measured critical points, kept
  as they are: thesis 4.2, 5.4).

Run ``.venv/bin/python examples/make_sample_data.py [DIR]`` (default ``examples/data``);
it overwrites the files above and nothing else, deterministically (fixed seeds).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

import creepgroan as cg
from creepgroan.analysis.ramps import ramp_experiment
from creepgroan.io.frf_dataset import frf_dataset
from creepgroan.io.frf_files import write_uff58
from creepgroan.io.netcdf import write_netcdf
from creepgroan.io.records import read_record
from creepgroan.io.synthetic import write_rig_recording


def rig_recording(directory: Path) -> None:
    model = cg.load_preset("idealized-brake").at(speed=0.2, pressure=9.0)
    sim = cg.simulate(model, duration=0.6, sample_rate=4000.0)
    write_rig_recording(sim, directory, formats=("csv", "tdms"), noise=0.01, seed=1)
    rec = read_record(directory / "rig.csv", channels=str(directory / "channels.toml"))
    write_netcdf(rec.drop_vars([v for v in rec.data_vars if rec[v].dims != ("time",)]),
                 directory / "rig.mat")  # fmt: skip


#: Motor speeds [rad/s] of the ramp recordings.
RAMP_SPEEDS = (0.2, 0.3)


def ramp_recordings(directory: Path) -> None:
    model = cg.load_preset("idealized-brake")
    for k, speed in enumerate(RAMP_SPEEDS):
        ramp = ramp_experiment(
            model, "pressure", 1.0, 7.0, ramp_time=4.0, fixed=speed, store_rate=1000.0, seed=k
        )
        sim = ramp.dataset[["torsion_angle", "speed", "pressure"]]  # no pad: smaller files
        tmp = directory / ".ramp"
        tmp.mkdir(exist_ok=True)
        try:
            rec = write_rig_recording(sim, tmp, formats=("csv",), noise=0.01, seed=2 + k)
            rec.files["csv"].replace(directory / f"ramp-{speed:g}.csv")
            rec.channel_map.replace(directory / "ramp-channels.toml")
        finally:
            for p in tmp.iterdir():
                p.unlink()
            tmp.rmdir()


def hammer_frf(directory: Path) -> None:
    modes = cg.load_preset("real-brake").structure.modes
    f = np.arange(2.5, 2500.0 + 1.25, 2.5)
    s = 2j * math.pi * f
    h = sum(m.alpha * s / (s * s + m.damping * s + m.stiffness) for m in modes)
    rng = np.random.default_rng(5)
    level = 0.02 * (1.0 + 2.0 * (np.abs(h) < 0.2 * np.abs(h).max()))  # worse between peaks
    noise = level * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)) / math.sqrt(2)
    coherence = 1.0 / (1.0 + level**2 / 0.02**2 * 0.01)
    ds = frf_dataset(
        f,
        h * (1 + noise),
        response="velocity",
        coherence=coherence,
        estimator="H1",
        averages=5,
        source="synthetic hammer test, real-brake pad",
    )
    path = directory / "hammer.uff"
    if path.exists():
        path.unlink()
    write_uff58(path, ds, description="pad mobility, synthetic hammer test")


def main(argv: list[str]) -> int:
    directory = Path(argv[0]) if argv else Path(__file__).parent / "data"
    directory.mkdir(parents=True, exist_ok=True)
    rig_recording(directory)
    ramp_recordings(directory)
    hammer_frf(directory)
    total = sum(p.stat().st_size for p in directory.iterdir() if p.is_file())
    print(f"wrote the sample files in {directory} ({total / 1e6:.2f} MB in all)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
