"""tools/paper_tables.py: Monte Carlo statistics and the extra metrics from case CSVs."""
import csv
import math

import pytest

from tools import paper_tables

DEG = math.pi / 180.0


def write_case(path, errors_deg, dt=1.0, setpoint_deg=50.0):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", "ship.heading", "autopilot.rudder_order"])
        for k, e in enumerate(errors_deg):
            w.writerow([k * dt, (setpoint_deg + e) * DEG, 0.0])


def write_table(tmp_path, cases):
    """cases: (variant, seed, J, errors_deg)"""
    path = tmp_path / "mc.table.csv"
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "index", "variant", "disturbances.seed", "status", "error", "J_deg2",
                    "overshoot_deg", "settling_time_s", "csv", "metadata"])
        for i, (variant, seed, J, errors) in enumerate(cases):
            case = tmp_path / f"c{i}.csv"
            write_case(case, errors)
            w.writerow([f"c{i}", i, variant, seed, "ok", "", J, 1.0, "nan" if i == 0 else 100.0, case.name, ""])
    return path


def test_statistics_per_variant_and_the_J_ratio_is_taken_per_seed(tmp_path):
    settle = [-50.0] * 10 + [0.5] * 90  # inside +-1 deg from t = 10 s on
    table = write_table(tmp_path, [("6 s", 1, 100.0, settle), ("8 s", 1, 90.0, settle),
                                   ("6 s", 2, 200.0, settle), ("8 s", 2, 140.0, settle)])
    axes, groups, seed_col = paper_tables.summarise(table, 50.0, None)
    assert axes == ["variant"] and seed_col == "disturbances.seed"
    assert sorted(v["J_ratio"] for v in groups[("8 s",)].values()) == pytest.approx([0.7, 0.9])
    one = groups[("6 s",)]["1"]
    assert one["settling_1deg_s"] == 10.0
    assert one["steady_error_deg"] == pytest.approx(0.5)
    assert one["heading_sd_deg"] == pytest.approx(0.0, abs=1e-9)
    text = paper_tables.markdown(table, axes, groups, seed_col)
    assert "| J [deg^2] | 150 ± 71 [100, 200] | 115 ± 35 [90, 140] | 6127.88 / 4430.05 |" in text
    assert "0.800 ± 0.141 [0.700, 0.900]" in text and "0.723" in text
    assert "never 1/2" in text  # case 0's settling_time_s is nan: counted, not averaged


def test_a_heading_outside_the_band_at_the_end_never_settles_and_sd_sees_the_waves(tmp_path):
    waves = [2.0 * math.sin(0.5 * k) for k in range(200)]
    write_case(tmp_path / "w.csv", waves)
    m = paper_tables.case_metrics(tmp_path / "w.csv", 50.0)
    assert math.isnan(m["settling_1deg_s"])
    assert m["heading_sd_deg"] == pytest.approx(2.0 / math.sqrt(2.0), rel=0.05)


def test_a_table_that_is_not_a_sweep_table_is_refused_naming_the_file(tmp_path, capsys):
    bad = tmp_path / "other.csv"
    bad.write_text("a,b\n1,2\n")
    assert paper_tables.main([str(bad)]) == 2
    err = capsys.readouterr().err
    assert "other.csv" in err and "nfad sweep" in err
    assert paper_tables.main([str(tmp_path / "missing.csv")]) == 2
    assert "missing.csv" in capsys.readouterr().err
