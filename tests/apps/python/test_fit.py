"""macrocal.fit, apply and the inputs: the same answers as the CLI."""

import json

import numpy as np
import pandas as pd
import pytest

import macrocal
from conftest import CALAMARI, TEMPERATURE


def read(path):
    return pd.read_csv(path, float_precision="round_trip")


def test_fit_of_a_dataframe_writes_the_clis_parameter_file(cli, tmp_path):
    cli("fit", "--model", "tof", "--unit", "cm", "--method", "joint",
        CALAMARI, "-o", tmp_path / "cli.json")
    result = macrocal.fit(read(CALAMARI), model="tof", unit="cm",
                          method="joint")
    result.save(tmp_path / "py.json")
    assert (tmp_path / "py.json").read_bytes() == \
        (tmp_path / "cli.json").read_bytes()
    assert result.json == json.loads((tmp_path / "cli.json").read_text())
    # From the path too.
    assert macrocal.fit(str(CALAMARI), model="tof", unit="cm").json_text == \
        result.json_text


def test_fit_of_the_temperature_example_equals_the_cli(cli, tmp_path):
    cli("fit", "--model", "temperature", TEMPERATURE, "-o", tmp_path / "c.json")
    result = macrocal.fit(read(TEMPERATURE), model="temperature")
    result.save(tmp_path / "p.json")
    assert (tmp_path / "p.json").read_bytes() == \
        (tmp_path / "c.json").read_bytes()
    assert result.model == "temperature"
    assert set(result.parameters["parameter"]) == {"offset", "gain"}


def test_result_tables(cli, tmp_path):
    frame = read(CALAMARI)
    result = macrocal.fit(frame, model="tof", unit="cm")
    p = result.parameters
    assert list(p.columns) == ["device", "parameter", "value", "sigma", "unit",
                               "status"]
    assert len(p) == 32 * 4
    assert list(p["parameter"][:4]) == ["tx_bias", "rx_bias", "tx_gain",
                                        "rx_gain"]
    n0 = result.json["devices"][0]
    row = p[(p.device == n0["id"]) & (p.parameter == "rx_gain")].iloc[0]
    assert row.value == n0["parameters"]["rx_gain"]["value"]
    assert row.sigma == n0["parameters"]["rx_gain"]["sigma"]
    wide = result.parameters_wide
    assert len(wide) == 32 and "tx_bias_sigma" in wide.columns
    # Residuals: the CLI's --residuals file, the input rows kept.
    cli("fit", "--model", "tof", "--unit", "cm", CALAMARI, "-o",
        tmp_path / "p.json", "--residuals", tmp_path / "r.csv")
    expected = read(tmp_path / "r.csv")
    r = result.residuals
    assert list(r.columns) == list(expected.columns)
    assert np.array_equal(r["residual"].to_numpy(),
                          expected["residual"].to_numpy())
    assert np.array_equal(r["measured"].to_numpy(), frame["measured"].to_numpy())
    s = result.statistics
    assert s["observations"] == 992 and s["unknowns"] == 126
    assert s["rms"] == result.json["fit"]["rms_residual"]
    assert "RMS residual" in result.text and result.method == "joint"
    assert isinstance(result.notes, list)


def test_apply_equals_the_cli(cli, tmp_path):
    cli("fit", "--model", "tof", "--unit", "cm", CALAMARI, "-o",
        tmp_path / "p.json")
    cli("apply", "--params", tmp_path / "p.json", CALAMARI, "-o",
        tmp_path / "cal.csv")
    expected = (tmp_path / "cal.csv").read_text()
    result = macrocal.fit(read(CALAMARI), model="tof", unit="cm")
    for params in (result, result.json, tmp_path / "p.json"):
        out = macrocal.apply(params, CALAMARI)
        assert out.attrs["csv"] == expected
    frame = read(CALAMARI)
    out = macrocal.apply(result, frame, column="distance")
    assert list(out.columns) == list(frame.columns) + ["distance"]
    assert np.array_equal(out["distance"].to_numpy(),
                          read(tmp_path / "cal.csv")["calibrated"].to_numpy())


def test_a_bad_cell_names_the_row_line_and_column(cli, tmp_path):
    frame = read(CALAMARI).head(10).copy()
    frame["measured"] = frame["measured"].astype(object)
    frame.loc[3, "measured"] = "abc"
    with pytest.raises(macrocal.InputError) as error:
        macrocal.fit(frame, model="tof", unit="cm")
    # Row 3 is line 5; measured is the third column.
    assert str(error.value) == \
        "DataFrame:5:3 (measured): measured 'abc' is not a number"
    assert error.value.code == "invalid_input"
    # The CLI says the same of the same rows in a file.
    path = tmp_path / "bad.csv"
    frame.to_csv(path, index=False)
    done = cli("fit", "--model", "tof", "--unit", "cm", path, check=False)
    assert done.returncode == 2
    assert done.stderr.strip() == \
        f"macrocal fit: error: {path}:5:3 (measured): measured 'abc' is not a number"


def test_missing_column_and_bad_options_are_input_errors():
    frame = read(CALAMARI).drop(columns=["truth"])
    with pytest.raises(macrocal.InputError, match="^DataFrame"):
        macrocal.fit(frame, model="tof", unit="cm")
    with pytest.raises(macrocal.InputError, match="model 'tof'"):
        macrocal.fit(read(CALAMARI), model="tof", no_such_option=1)
    with pytest.raises(macrocal.InputError, match="model 'tof'"):
        macrocal.fit(read(CALAMARI), model="tof", tie_tx_rx="yes")
    with pytest.raises(macrocal.InputError):
        macrocal.fit(read(CALAMARI), model="no-such-model")
    with pytest.raises(macrocal.InputError, match="no such file"):
        macrocal.fit("/nonexistent/obs.csv", model="tof")
    with pytest.raises(macrocal.InputError, match="options= takes"):
        macrocal.fit(read(CALAMARI), options={"bogus": 1})
    with pytest.raises(macrocal.InputError, match="^method must be a text"):
        macrocal.fit(read(CALAMARI), method=3)
    with pytest.raises(macrocal.InputError, match="^data: expected"):
        macrocal.fit(42)
    with pytest.raises(macrocal.InputError, match="^unknown method 'bogus'"):
        macrocal.fit(read(CALAMARI), method="bogus")


def test_an_unidentifiable_fit_is_an_error_not_an_input_error(cli, tmp_path):
    frame = pd.DataFrame({"transmitter": ["a", "b", "a", "b"],
                          "receiver": ["b", "a", "b", "a"],
                          "measured": [10.0, 11.0, 12.0, 13.0],
                          "truth": [9.0, 9.0, 10.0, 10.0]})
    with pytest.raises(macrocal.Error) as error:
        macrocal.fit(frame, model="tof", unit="cm", gauge="reference",
                     options={"strict": True, "reference": "a"})
    assert not isinstance(error.value, macrocal.InputError)
    assert error.value.code == "unidentifiable"
    frame.to_csv(tmp_path / "t.csv", index=False)
    done = cli("fit", "--model", "tof", "--unit", "cm", "--strict", "--gauge",
               "reference", "--reference", "a", tmp_path / "t.csv",
               check=False)
    assert done.returncode == 1
    assert done.stderr.splitlines()[0] == f"macrocal fit: error: {error.value}"


def test_numpy_arrays_fit_as_the_dataframe_does():
    frame = read(CALAMARI)
    arrays = {c: frame[c].to_numpy() for c in frame.columns}
    assert isinstance(arrays["measured"], np.ndarray)
    from_arrays = macrocal.fit(arrays, model="tof", unit="cm")
    assert from_arrays.json_text == \
        macrocal.fit(frame, model="tof", unit="cm").json_text
    lists = {c: frame[c].tolist() for c in frame.columns}
    assert macrocal.fit(lists, model="tof", unit="cm").json_text == \
        from_arrays.json_text


def test_floats_round_trip_exactly():
    # Values a short format would round: 17 significant digits are needed.
    values = [0.1 + 0.2, 1 / 3, 2.0 ** -40, 123456.78901234567]
    frame = pd.DataFrame({"transmitter": ["a", "b", "a", "b"],
                          "receiver": ["b", "a", "b", "a"],
                          "measured": values, "truth": [1.0] * 4})
    from macrocal import _input
    text = _input.frame_to_csv(frame)
    back = pd.read_csv(__import__("io").StringIO(text),
                       float_precision="round_trip")
    assert back["measured"].tolist() == values


def test_model_options_reach_the_model(tmp_path, cli):
    cli("fit", "--model", "tof", "--unit", "cm", "--tie-tx-rx", "--fixed-gain",
        CALAMARI, "-o", tmp_path / "c.json")
    result = macrocal.fit(read(CALAMARI), model="tof", unit="cm",
                          tie_tx_rx=True, fixed_gain=True)
    assert result.json_text == (tmp_path / "c.json").read_text()
    assert result.json["model"]["options"]["tie_tx_rx"] is True


def test_holds_priors_and_losses_equal_the_cli(tmp_path, cli):
    cli("fit", "--model", "tof", "--unit", "cm", "--loss", "huber",
        "--hold", "n3:tx_bias=0", "--prior", "*:tx_gain=0.45,0.02",
        "--gauge", "reference", CALAMARI, "-o", tmp_path / "c.json")
    result = macrocal.fit(read(CALAMARI), model="tof", unit="cm",
                          loss="huber", hold="n3:tx_bias=0",
                          prior=["*:tx_gain=0.45,0.02"], gauge="reference")
    assert result.json_text == (tmp_path / "c.json").read_text()
    # The same holds as a table: the hold file's reader.
    table = pd.DataFrame({"device": ["n3"], "parameter": ["tx_bias"],
                          "value": [0.0]})
    (tmp_path / "hold.csv").write_text("device,parameter,value\nn3,tx_bias,0\n")
    cli("fit", "--model", "tof", "--unit", "cm", "--hold-file",
        tmp_path / "hold.csv", CALAMARI, "-o", tmp_path / "h.json")
    held = macrocal.fit(read(CALAMARI), model="tof", unit="cm", hold=table)
    assert held.json_text == (tmp_path / "h.json").read_text()
    bad = pd.DataFrame({"device": ["n3"], "parameter": ["no_such"],
                        "value": [0.0]})
    with pytest.raises(macrocal.InputError, match="hold DataFrame"):
        macrocal.fit(read(CALAMARI), model="tof", unit="cm", hold=bad)


def test_aggregate_and_exclude_faults(tmp_path, cli):
    result = macrocal.fit(read(CALAMARI), model="tof", unit="cm",
                          aggregate="median")
    assert result.residuals is None
    cli("fit", "--model", "tof", "--unit", "cm", "--exclude-faults",
        CALAMARI, "-o", tmp_path / "c.json")
    excluded = macrocal.fit(read(CALAMARI), model="tof", unit="cm",
                            exclude_faults=True)
    assert excluded.json_text == (tmp_path / "c.json").read_text()
    assert excluded.faults is not None and "excluded" in excluded.json
    assert excluded.notes and "excluded" in excluded.notes[0]


def test_models_and_version():
    entries = macrocal.models()
    names = {m["name"] for m in entries if m["type"] == "model"}
    assert {"tof", "tof-full", "rssi", "clock", "temperature"} <= names
    layouts = {m["layout"] for m in entries if m["type"] == "layout"}
    assert "calamari" in layouts
    tof = next(m for m in entries if m.get("name") == "tof")
    assert "joint" in tof["methods"]
    assert any(o["name"] == "tie_tx_rx" for o in tof["options"])
    assert macrocal.__version__.count(".") == 2


def test_where_selects_rows_as_the_clis_where(cli, tmp_path):
    # Half the rows in phase "a": the same parameter file as --where, and
    # apply calibrates the rows the condition keeps.
    frame = read(CALAMARI)
    frame["phase"] = np.where(np.arange(len(frame)) % 2 == 0, "a", "b")
    path = tmp_path / "phased.csv"
    frame.to_csv(path, index=False, float_format="%.17g")
    cli("fit", "--model", "tof", "--unit", "cm", "--where", "phase=a", path,
        "-o", tmp_path / "cli.json")
    result = macrocal.fit(frame, model="tof", unit="cm", where="phase=a")
    result.save(tmp_path / "py.json")
    assert (tmp_path / "py.json").read_bytes() == \
        (tmp_path / "cli.json").read_bytes()
    assert result.statistics["observations"] == len(frame) // 2
    assert macrocal.fit(frame, model="tof", unit="cm",
                        where={"phase": "a"}).json_text == result.json_text
    kept = macrocal.apply(result, frame, where=["phase=b"])
    assert len(kept) == len(frame) // 2
    with pytest.raises(macrocal.InputError, match="no column 'channel'"):
        macrocal.fit(frame, model="tof", unit="cm", where="channel=11")


def test_the_report_module_is_an_attribute_of_the_package():
    assert macrocal.report.render_html is not None
    with pytest.raises(AttributeError):
        macrocal.no_such_thing
