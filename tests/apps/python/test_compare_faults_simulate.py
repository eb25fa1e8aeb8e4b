"""macrocal.compare, faults and simulate against the CLI and known answers."""

import json

import numpy as np
import pandas as pd
import pytest

import macrocal
from conftest import CALAMARI, TEMPERATURE


def read(path):
    return pd.read_csv(path, float_precision="round_trip")


def test_compare_rows_equal_the_clis_json(cli):
    done = cli("compare", "--model", "tof", "--unit", "cm", "--folds", "3",
               "--format", "json", CALAMARI)
    expected = json.loads(done.stdout)
    table = macrocal.compare(read(CALAMARI), model="tof", unit="cm", folds=3)
    two = macrocal.compare(CALAMARI, model="tof", unit="cm", folds=3,
                           methods="mean,joint")
    assert list(two["method"]) == ["mean", "joint"]
    assert two.iloc[1]["heldout_rmse"] == \
        expected["methods"]["joint"]["heldout"]["rmse"]
    assert list(table["method"]) == list(expected["methods"])
    assert list(table["method"]) == ["none", "uniform", "iterative", "mean",
                                     "joint"]
    for _, row in table.iterrows():
        entry = expected["methods"][row["method"]]
        for part in ("train", "heldout"):
            for key, value in entry[part].items():
                got = row[f"{part}_{key}"]
                assert (got == value or (value is None and got is None)
                        or (value is None and got != got)), (row["method"], key)
    assert table.attrs["observations"] == expected["observations"]
    assert table.attrs["unit"] == "cm"
    assert table.attrs["input"] == "DataFrame"
    assert {k: v for k, v in table.attrs["json"].items() if k != "input"} == \
        {k: v for k, v in expected.items() if k != "input"}
    # From the path, the whole JSON is the CLI's.
    assert macrocal.compare(CALAMARI, model="tof", unit="cm",
                            folds=3).attrs["json"] == expected


def test_compare_of_events_with_blocked_folds(cli):
    done = cli("compare", "--model", "temperature", "--folds", "blocked",
               "--format", "json", TEMPERATURE)
    table = macrocal.compare(TEMPERATURE, model="temperature", folds="blocked")
    assert table.attrs["json"] == json.loads(done.stdout)
    assert table.attrs["text"].startswith(str(TEMPERATURE))


def test_faults_equal_the_cli(cli, tmp_path):
    done = cli("faults", "--model", "tof", "--unit", "cm", "--format", "json",
               CALAMARI)
    expected = json.loads(done.stdout)
    report = macrocal.faults(read(CALAMARI), model="tof", unit="cm")
    assert report.json == expected
    flagged = expected["flagged_observations"]
    assert flagged, "the bundled testbed has readings the tests reject"
    assert set(report.readings.loc[report.readings["flagged"], "line"]) == \
        {r["line"] for r in flagged}
    # A reading's row: line - 2 of the DataFrame.
    first = flagged[0]
    row = report.readings[report.readings["line"] == first["line"]].iloc[0]
    assert [row["transmitter"], row["receiver"]] == first["devices"]
    assert len(report.readings) == expected["observations"]
    assert list(report.devices.columns)[:3] == ["id", "role", "kind"]
    assert report.passed == expected["final"]["passed"]
    assert "flagged observations" in report.text


def test_faults_against_a_calibration_equal_the_cli(cli, tmp_path):
    cli("fit", "--model", "tof", "--unit", "cm", CALAMARI, "-o",
        tmp_path / "p.json")
    done = cli("faults", "--params", tmp_path / "p.json", "--format", "json",
               CALAMARI)
    expected = json.loads(done.stdout)
    fit = macrocal.fit(read(CALAMARI), model="tof", unit="cm")
    report = macrocal.faults(read(CALAMARI), params=tmp_path / "p.json")
    assert report.json == expected
    # A FitResult is read from memory, named "parameters" in the report.
    from_result = macrocal.faults(read(CALAMARI), params=fit)
    assert from_result.json_text == \
        done.stdout.replace(str(tmp_path / "p.json"), "parameters")
    assert from_result.json["calibration"] == "parameters"
    with pytest.raises(macrocal.InputError, match="without refitting"):
        macrocal.faults(read(CALAMARI), params=fit, hold="n1")


def test_simulate_equals_the_cli(cli, tmp_path):
    cli("simulate", "calamari", "--seed", "5", "-o", tmp_path / "obs.csv",
        "--truth-params", tmp_path / "truth.json", "--positions-out",
        tmp_path / "pos.csv")
    sim = macrocal.simulate("calamari", seed=5)
    assert sim.csv == (tmp_path / "obs.csv").read_text()
    assert sim.truth_text == (tmp_path / "truth.json").read_text()
    assert sim.model == "tof"
    assert sim.positions is not None and len(sim.positions) == 32
    assert sim.observations.equals(read(tmp_path / "obs.csv"))
    # numpy scalars are options like Python's own.
    assert macrocal.simulate("calamari", seed=np.int64(5)).csv == sim.csv
    with pytest.raises(macrocal.InputError):
        macrocal.simulate("no-such-layout")
    with pytest.raises(macrocal.InputError, match="calamari"):
        macrocal.simulate("calamari", no_such_option=3)


def test_simulate_then_fit_recovers_the_truth_without_noise():
    sim = macrocal.simulate("calamari", seed=3, noise_free=True)
    result = macrocal.fit(sim.observations, model="tof", unit="cm")
    assert result.statistics["rms_residual"] < 1e-9
    # Sum-to-zero and the truth's gauge differ by the gauge directions;
    # what a pair sees does not: tx_bias[i] + rx_bias[j], tx_gain[i] +
    # rx_gain[j].
    truth = {d["id"]: {k: v["value"] for k, v in d["parameters"].items()}
             for d in sim.truth["devices"]}
    wide = result.parameters_wide.set_index("device")
    devices = sorted(truth)
    for i in devices[:8]:
        for j in devices[-8:]:
            if i == j:
                continue
            assert wide.loc[i, "tx_bias"] + wide.loc[j, "rx_bias"] == \
                pytest.approx(truth[i]["tx_bias"] + truth[j]["rx_bias"],
                              abs=1e-7)
            assert wide.loc[i, "tx_gain"] + wide.loc[j, "rx_gain"] == \
                pytest.approx(truth[i]["tx_gain"] + truth[j]["rx_gain"],
                              abs=1e-9)
    calibrated = macrocal.apply(result, sim.observations)
    assert np.allclose(calibrated["calibrated"], calibrated["truth"],
                       rtol=0, atol=1e-7)


def test_events_simulate_and_fit_in_memory_as_from_the_file(cli, tmp_path):
    sim = macrocal.simulate("clock", seed=2)
    (tmp_path / "c.csv").write_text(sim.csv)
    cli("fit", "--model", "clock", tmp_path / "c.csv", "-o", tmp_path / "c.json")
    result = macrocal.fit(sim.observations, model="clock")
    assert result.json_text == (tmp_path / "c.json").read_text()


def test_localisation_positions_from_a_dataframe(cli, tmp_path):
    sim = macrocal.simulate("calamari", seed=5)
    anchors = sim.positions.iloc[[0, 5, 27, 31]]
    (tmp_path / "obs.csv").write_text(sim.csv)
    anchors.to_csv(tmp_path / "anchors.csv", index=False)
    cli("fit", "--model", "tof", "--unit", "cm", "--positions",
        tmp_path / "anchors.csv", tmp_path / "obs.csv", "-o",
        tmp_path / "c.json", "--positions-out", tmp_path / "pos.csv")
    result = macrocal.fit(sim.observations, model="tof", unit="cm",
                          positions=anchors)
    # The notes name the anchors' input: the file, or "positions DataFrame".
    assert result.json_text == (tmp_path / "c.json").read_text().replace(
        str(tmp_path / "anchors.csv"), "positions DataFrame")
    assert result.positions.equals(read(tmp_path / "pos.csv"))


def test_fault_readings_of_a_file_keep_their_lines_past_a_blank_line(tmp_path):
    lines = CALAMARI.read_text().splitlines(keepends=True)
    path = tmp_path / "blank.csv"
    path.write_text("".join(lines[:200] + ["\n"] + lines[200:]))
    report = macrocal.faults(path, model="tof", unit="cm")
    flagged = report.json["flagged_observations"]
    assert any(r["line"] > 201 for r in flagged)
    rows = report.readings[report.readings["flagged"]]
    assert [[t, r] for t, r in zip(rows["transmitter"], rows["receiver"])] == \
        [r["devices"] for r in flagged]
