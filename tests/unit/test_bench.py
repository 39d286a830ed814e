"""`slipsim bench`: the report's shape and input errors (no timing assertions)."""
from __future__ import annotations

import json

import pytest

from slipsim.bench import parse_cases
from slipsim.cli import main
from slipsim.errors import ConfigError

CASE_KEYS = {"case", "n_slider", "threads", "pss_median", "pss_runs", "build_s",
             "state_bytes_per_particle", "peak_rss_bytes_per_particle", "output_share"}


def test_bench_json_reports_every_measurement(capsys):
    assert main(["bench", "--cases", "6x5x3", "--seconds", "0.2", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert {"cases", "compile_s", "cache", "machine"} <= report.keys()
    assert report["cache"] in ("cold", "warm", "in-process", "unknown")
    assert report["compile_s"] >= 0
    assert {"cpu", "cores", "numba", "numpy"} <= report["machine"].keys()
    assert "lammps" not in report            # only with --vs-lammps
    (case,) = report["cases"]
    assert CASE_KEYS <= case.keys()
    assert case["case"] == "6x5x3" and case["n_slider"] == 90 and case["threads"] >= 1
    assert len(case["pss_runs"]) == 3 and all(p > 0 for p in case["pss_runs"])
    assert min(case["pss_runs"]) <= case["pss_median"] <= max(case["pss_runs"])
    assert case["build_s"] > 0
    assert 0 <= case["output_share"] <= 1
    assert 0 < case["state_bytes_per_particle"] < 500
    assert case["peak_rss_bytes_per_particle"] > case["state_bytes_per_particle"]


@pytest.mark.parametrize("bad", ["10x10", "10x10x4,abc", "", "10x10x1"])
def test_bad_cases_exit_2_with_one_line(capsys, bad):
    assert main(["bench", "--cases", bad, "--json"]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert err.startswith("slipsim: error:") and "\n" not in err and "--cases" in err
    assert captured.out == ""


def test_parse_cases():
    assert parse_cases("10x10x4, 40X40x16") == [(10, 10, 4), (40, 40, 16)]
    with pytest.raises(ConfigError):
        parse_cases("10x10x4,")
