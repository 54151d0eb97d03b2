"""The Python module against the stiffmap executable it is built with (ctest: python_module).

STIFFMAP_BINARY names the executable, STIFFMAP_TEST_DIR a scratch folder; PYTHONPATH holds the
built package (python/CMakeLists.txt)."""
import csv
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import stiffmap

BINARY = os.environ.get("STIFFMAP_BINARY", "stiffmap")
SMALL_REGION = "-350:350,350:700"  # with poses outside the workspace in its corners
SMALL_STEP = 175  # 5 x 3 poses


def run(*args, check_rc=None):
    p = subprocess.run([BINARY, *args], capture_output=True, text=True)
    if check_rc is not None:
        assert p.returncode == check_rc, p.stderr
    return p


def same_number(a, b):
    """Equal to the bit (NaN equal to NaN)."""
    a, b = float(a), float(b)
    return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1, a) == math.copysign(1, b))


def compare_json(cli, py, path="", skip=("seconds",)):
    """Every value of the CLI's document is in the module's result, numbers equal to the bit."""
    if isinstance(cli, dict):
        assert isinstance(py, dict), path
        for k, v in cli.items():
            if k in skip:
                continue
            assert k in py, f"{path}/{k} missing"
            compare_json(v, py[k], f"{path}/{k}", skip)
    elif isinstance(cli, list):
        assert len(cli) == len(py), path
        for i, (a, b) in enumerate(zip(cli, py)):
            compare_json(a, b, f"{path}[{i}]", skip)
    elif isinstance(cli, bool) or isinstance(cli, str):
        assert cli == py, path
    else:
        assert same_number(cli, py), f"{path}: {cli!r} != {py!r}"


def test_defaults_round_trip(tmp_path):
    c = stiffmap.Config()
    text = c.toml()
    assert text == run("config", check_rc=0).stdout
    f = tmp_path / "defaults.toml"
    f.write_text(text)
    loaded = stiffmap.Config.load(str(f))
    assert loaded == c
    assert loaded.toml() == text


def test_set_get_and_load_overrides(tmp_path):
    c = stiffmap.Config().set("material.E_GPa", 70.5).set("fe.elements_per_link", 6)
    assert c.get("material.E_GPa") == 70.5
    assert c.get("fe.elements_per_link") == 6
    assert c != stiffmap.Config()
    f = tmp_path / "c.toml"
    f.write_text(c.toml())
    assert stiffmap.Config.load(str(f)) == c
    assert "material.E_GPa" in stiffmap.Config.keys()


def test_rejected_value_raises_the_cli_message():
    with pytest.raises(ValueError) as e:
        stiffmap.Config().set("links.l1.length_mm", -5)
    msg = str(e.value)
    assert "links.l1.length_mm" in msg
    cli = run("--set", "links.l1.length_mm=-5", "config", check_rc=2)
    assert cli.stderr.strip() == "stiffmap: error: " + msg


def test_rejected_key_raises_the_cli_message():
    with pytest.raises(ValueError) as e:
        stiffmap.Config().set("links.l1.lenght_mm", 5)
    msg = str(e.value)
    assert "links.l1.lenght_mm" in msg
    cli = run("--set", "links.l1.lenght_mm=5", "config", check_rc=2)
    assert cli.stderr.strip() == "stiffmap: error: " + msg


def test_rejected_config_file_raises_value_error(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[material]\nE_GPa = -1.0\n")
    with pytest.raises(ValueError, match="E_GPa"):
        stiffmap.Config.load(str(f))


def test_point_agrees_with_point_json():
    r = stiffmap.point(0.0, 0.55, stiffmap.Config())
    cli = json.loads(run("point", "0", "550", "--json", check_rc=0).stdout)
    compare_json(cli, r)
    assert r["reachable"] is True and r["reason"] == "reachable"
    for v in ("passive", "no_passive"):
        fe, lumped = r["fe"][v], r["lumped"][v]
        n = 3 if v == "passive" else 2
        assert fe["compliance"].shape == (n, n) and lumped["compliance"].shape == (n, n)
        assert fe["frequencies_hz"].dtype == np.float64
        assert fe["modes_at_B"].shape == (len(fe["frequencies_hz"]), n)
        assert fe["matched_to_lumped"].dtype == np.int64
        assert fe["certified"] is True and fe["certificate"]["status"]
        # lumped and FE agree at this pose within a few per cent in f1
        assert abs(lumped["frequencies_hz"][0] / fe["frequencies_hz"][0] - 1) < 0.05
    assert r["joints"]["points_m"]["B"][1] == pytest.approx(0.55)
    assert r["fe_certified"] is True


def test_point_with_a_configuration_follows_it():
    base = stiffmap.point(0.0, 0.55)
    stiffer = stiffmap.point(0.0, 0.55, stiffmap.Config().set("material.E_GPa", 140))
    assert stiffer["fe"]["passive"]["deflection"]["y_m"] < base["fe"]["passive"]["deflection"]["y_m"]


def test_unreachable_pose_is_a_result():
    r = stiffmap.point(0.0, 0.0)
    assert r["reachable"] is False
    assert r["reason"] != "reachable" and r["reason"].isidentifier()
    cli = json.loads(run("point", "0", "0", "--json", check_rc=3).stdout)
    assert cli["reachable"] is False
    assert r["reason_text"] == cli["reason"]
    assert "fe" not in r and "lumped" not in r


def test_configuration_rejected_as_a_whole_raises_the_cli_message():
    # Each key alone is allowed; together they are not, found when a pose or a map is asked.
    c = stiffmap.Config().set("workspace.cursor_min_mm", 10000)
    with pytest.raises(ValueError) as e:
        stiffmap.point(0.0, 0.55, c)
    cli = run("--set", "workspace.cursor_min_mm=10000", "point", "0", "550", check_rc=2)
    assert cli.stderr.strip() == "stiffmap: error: " + str(e.value)
    with pytest.raises(ValueError, match="cursor_min_mm"):
        stiffmap.map(c, region_mm=SMALL_REGION, step_mm=SMALL_STEP, dataframe=False)


def read_map_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def assert_columns_equal_csv(cols, header, rows):
    assert list(cols.keys()) == header
    for k, name in enumerate(header):
        values = cols[name]
        assert len(values) == len(rows), name
        for i, row in enumerate(rows):
            cell, v = row[k], values[i]
            if values.dtype.kind in "fiu":
                expected = float("nan") if cell == "" else float(cell)
                assert same_number(v, expected), f"{name} row {i}: {v!r} != {cell!r}"
            else:
                assert str(v) == cell, f"{name} row {i}"


def test_map_columns_equal_map_csv(tmp_path):
    out = tmp_path / "map"
    run("map", "--region", SMALL_REGION, "--step", str(SMALL_STEP), "--out", str(out),
        "--no-figures", "--threads", "2", check_rc=0)
    header, rows = read_map_csv(out / "map.csv")
    cols = stiffmap.map(stiffmap.Config(), region_mm=SMALL_REGION, step_mm=SMALL_STEP,
                        threads=2, dataframe=False)
    assert len(rows) == 15
    assert_columns_equal_csv(cols, header, rows)
    assert (cols["reason"] != "reachable").any(), "the grid should hold unreachable poses"
    # The tuple form of the region is the same grid.
    again = stiffmap.map(region_mm=(-350, 350, 350, 700), step_mm=SMALL_STEP, dataframe=False)
    assert_columns_equal_csv(again, header, rows)


def test_map_with_a_selection_equals_map_csv(tmp_path):
    out = tmp_path / "map"
    run("map", "--region", "-50:50,500:600", "--step", "50", "--out", str(out), "--no-figures",
        "--model", "fe", "--variant", "passive", "--no-fe-error", check_rc=0)
    header, rows = read_map_csv(out / "map.csv")
    cols = stiffmap.map(region_mm="-50:50,500:600", step_mm=50, model="fe", variant="passive",
                        fe_error=False, dataframe=False)
    assert_columns_equal_csv(cols, header, rows)


def test_map_threads_1_and_2_equal():
    a = stiffmap.map(region_mm=SMALL_REGION, step_mm=SMALL_STEP, threads=1, dataframe=False)
    b = stiffmap.map(region_mm=SMALL_REGION, step_mm=SMALL_STEP, threads=2, dataframe=False)
    assert list(a) == list(b)
    for name in a:
        if a[name].dtype.kind == "f":
            assert np.array_equal(a[name], b[name], equal_nan=True), name
        else:
            assert (a[name] == b[name]).all(), name


def test_map_bad_arguments_raise_value_error():
    with pytest.raises(ValueError, match="region"):
        stiffmap.map(region_mm="nonsense", dataframe=False)
    with pytest.raises(ValueError, match="threads"):
        stiffmap.map(region_mm=SMALL_REGION, step_mm=SMALL_STEP, threads=-1, dataframe=False)
    with pytest.raises(ValueError, match="model"):
        stiffmap.map(region_mm=SMALL_REGION, model="beam", dataframe=False)


def test_map_releases_the_gil():
    done = []
    t = threading.Thread(target=lambda: done.append(
        stiffmap.map(region_mm="-100:100,500:600", step_mm=5, threads=1, dataframe=False)))
    ticks = 0
    start = time.monotonic()
    t.start()
    while t.is_alive():
        ticks += 1
        time.sleep(0.002)
    elapsed = time.monotonic() - start
    t.join()
    assert done
    # Holding the GIL, the loop above could not run while the map computes.
    if elapsed > 0.2:
        assert ticks > elapsed / 0.002 / 4, (ticks, elapsed)


def test_map_dataframe_when_pandas_is_importable():
    try:
        import pandas
    except ImportError:
        with pytest.raises(ImportError):
            stiffmap.map(region_mm=SMALL_REGION, step_mm=SMALL_STEP, dataframe=True)
        assert isinstance(stiffmap.map(region_mm=SMALL_REGION, step_mm=SMALL_STEP), dict)
        return
    df = stiffmap.map(region_mm=SMALL_REGION, step_mm=SMALL_STEP)
    assert isinstance(df, pandas.DataFrame) and len(df) == 15


def test_map_interrupted_raises_keyboard_interrupt():
    code = (
        "import sys, stiffmap\n"
        "print('started', flush=True)\n"
        "try:\n"
        "    stiffmap.map(step_mm=2, threads=1, dataframe=False)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(0)\n"
        "print('finished', flush=True)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=120)
    assert out.strip() == "interrupted" and p.returncode == 0
