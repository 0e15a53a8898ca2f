"""The NetCDF writer's encoding: lossless by default, BitRound with ``--significant-digits``.

Checks against the definition of BitRound (round the mantissa to nearest, ties to even)
and the error bound it implies, and the CF 1.11 quantization attributes.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from creepgroan.io.netcdf import (
    SIGNIFICANT_DIGITS,
    bitround,
    read_netcdf,
    significant_bits,
    write_netcdf,
)


def test_bitround_rounds_to_nearest_with_ties_to_even():
    ulp = 2.0**-10  # of the mantissa kept with 10 bits, at 1.0
    x = np.array([1 + ulp / 2, 1 + 1.5 * ulp, 1 + 0.49 * ulp, -(1 + 0.51 * ulp), 3.0])
    np.testing.assert_array_equal(bitround(x, 10), [1.0, 1 + 2 * ulp, 1.0, -(1 + ulp), 3.0])
    special = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0])
    out = bitround(special, 4)
    assert np.isnan(out[0]) and out[1] == np.inf and out[2] == -np.inf
    assert np.all(out[3:] == 0.0) and np.signbit(out[4])
    x32 = np.float32([1 + 2.0**-12])
    assert bitround(x32, 10).dtype == np.float32 and bitround(x32, 10)[0] == 1.0


@pytest.mark.parametrize("digits", [2, 4, 7, 12])
def test_kept_digits_bound_the_relative_error(digits):
    x = np.random.default_rng(digits).standard_normal(20000) * 10.0 ** np.arange(-10, 10).repeat(
        1000
    )
    y = bitround(x, significant_bits(digits))
    assert np.max(np.abs(y / x - 1)) <= 0.5 * 10.0**-digits


def _record(n=20000):
    t = np.arange(n) / 2000.0
    rng = np.random.default_rng(0)
    return xr.Dataset(
        {
            "torsion_angle": ("time", 1e-3 * np.sin(2 * np.pi * 30 * t) + 1e-9 * rng.random(n)),
            "stick": ("time", (np.sin(2 * np.pi * 30 * t) > 0).astype(np.int8)),
        },
        coords={"time": ("time", t, {"units": "s"})},
    )


def test_lossless_by_default_and_quantized_on_request(tmp_path):
    ds = _record()
    exact = write_netcdf(ds, tmp_path / "exact.nc")
    back = read_netcdf(exact)
    np.testing.assert_array_equal(back["torsion_angle"].values, ds["torsion_angle"].values)
    assert "quantization" not in back["torsion_angle"].attrs

    token = SIGNIFICANT_DIGITS.set(4)
    try:
        small = write_netcdf(ds, tmp_path / "q.nc")
    finally:
        SIGNIFICANT_DIGITS.reset(token)
    q = read_netcdf(small)
    rel = np.abs(q["torsion_angle"].values / ds["torsion_angle"].values - 1)
    assert 0 < np.max(rel) <= 0.5e-4
    np.testing.assert_array_equal(q["time"].values, ds["time"].values)  # coordinates exact
    np.testing.assert_array_equal(q["stick"].values, ds["stick"].values)
    attrs = q["torsion_angle"].attrs
    assert attrs["quantization"] == "quantization_info"
    assert attrs["quantization_nsb"] == significant_bits(4) == 14
    assert q["quantization_info"].attrs["algorithm"] == "bitround"
    assert q.attrs["Conventions"] == "CF-1.11"
    assert small.stat().st_size < 0.6 * exact.stat().st_size


def test_the_command_line_option(tmp_path, cli, capsys):
    out = tmp_path / "run.nc"
    args = ["simulate", "idealized-brake", "--duration", "0.05", "--sample-rate", "40000"]
    assert cli([*args, "--out", str(out), "--significant-digits", "5"]) == 0
    ds = read_netcdf(out)
    assert ds["torsion_rate"].attrs["quantization_nsb"] == significant_bits(5)
    capsys.readouterr()
    bad = tmp_path / "bad.nc"
    assert cli([*args, "--out", str(bad), "--significant-digits", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --significant-digits:")
    assert not bad.exists()
