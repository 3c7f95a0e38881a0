"""The Python package against the library and the command line: the same values, the same
validation, owned read-only arrays."""

import gc
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import ecm_remodel as ecm


def coarse(name="single-particle", **overrides):
    return ecm.Scenario.preset(name, mesh_scale=2.0, **overrides)


def test_presets_and_toml_round_trip():
    names = [n for n, _ in ecm.presets()]
    assert "tether-pair" in names and len(names) >= 20
    s = ecm.Scenario.preset("tether-pair")
    again = ecm.Scenario.from_toml(s.to_toml())
    assert again.to_toml() == s.to_toml()
    assert s.name == "tether-pair" and "tether-pair" in repr(s)


def test_bad_input_raises_input_error_naming_the_field():
    with pytest.raises(ecm.InputError, match="did you mean 'tether-pair'"):
        ecm.Scenario.preset("tether-pairs")
    s = ecm.Scenario.preset("tether-pair")
    with pytest.raises(ecm.InputError, match="particles.k"):
        s.set("particles.k", -1.0)
    with pytest.raises(ecm.InputError, match="contraction"):
        s.set("contraction", 150.0)
    assert issubclass(ecm.InputError, ecm.Error) and issubclass(ecm.RunError, ecm.Error)
    # A failed set leaves the scenario as it was.
    assert ecm.Scenario.from_toml(s.to_toml()).to_toml() == s.to_toml()


def test_a_run_returns_consistent_owned_read_only_arrays():
    r = ecm.run(coarse(), progress=False)
    n_nodes, n_cells = r.nodes.shape[0], r.cells.shape[0]
    assert r.displacement.shape == (n_nodes, 2) and r.deformed.shape == (n_nodes, 2)
    assert np.allclose(r.deformed, r.nodes + r.displacement)
    for field in (r.det_f, r.density_ratio, r.lambda1, r.lambda2, r.phase):
        assert field.shape == (n_cells,)
        assert not field.flags.writeable
    assert np.array_equal(r.density_ratio, 1.0 / r.det_f)
    assert np.all(r.lambda1 <= r.lambda2) and np.all(r.det_f > 0)
    with pytest.raises(ValueError):
        r.det_f[0] = 1.0
    # The arrays hold the solve's own buffers (moved, not copied), kept alive by the arrays.
    assert r.det_f.base is not None
    kept = r.density_ratio
    checksum = float(kept.sum())
    del r
    gc.collect()
    r = None
    assert float(kept.sum()) == checksum
    r = ecm.run(coarse(), progress=False)
    assert np.isfinite(r.summary["energy"]) and r.summary["converged"]
    assert r.summary["cells"] == n_cells
    assert len(r.steps) >= 1 and "energy" in r.steps[-1]
    # The fields at points, from the finite-element field: inside the matrix and not.
    p = r.probe([[3.0, 0.0], [0.0, 0.0]])
    assert list(p["inside"]) == [True, False]
    assert p["det_f"][0] > 0 and np.isnan(p["det_f"][1])
    along = r.probe(line=((2.5, 0.0), (6.0, 0.0)), samples=8)
    assert np.allclose(along["distance"], np.linspace(0.0, 3.5, 8))
    assert np.all(along["inside"]) and np.allclose(along["reference"][:, 1], 0.0)
    with pytest.raises(ecm.InputError, match="points or line"):
        r.probe()


def test_strain_energy_is_zero_at_rest_and_its_stress_the_gradient_of_w():
    f = np.array([np.eye(2), [[1.1, 0.05], [0.0, 0.9]]])
    w, p = ecm.strain_energy(f)
    assert w.shape == (2,) and p.shape == (2, 2, 2)
    assert abs(w[0]) < 1e-12 and np.allclose(p[0], 0.0, atol=1e-10)
    h = 1e-6
    for i in range(2):
        for j in range(2):
            d = np.zeros((1, 2, 2))
            d[0, i, j] = h
            wp, _ = ecm.strain_energy(f[1:] + d)
            wm, _ = ecm.strain_energy(f[1:] - d)
            assert abs((wp[0] - wm[0]) / (2 * h) - p[1, i, j]) < 1e-6
    w, _ = ecm.strain_energy(np.array([[[1.0, 0.0], [0.0, -1.0]]]))
    assert w[0] == np.inf
    with pytest.raises(ecm.InputError, match="preset"):
        ecm.strain_energy(f, preset="triphasic")


@pytest.mark.skipif("ECM_REMODEL_BIN" not in os.environ, reason="the command line's path")
def test_the_same_run_gives_the_command_lines_values(tmp_path):
    s = coarse()
    path = tmp_path / "s.toml"
    path.write_text(s.to_toml())
    out = tmp_path / "run"
    subprocess.run(
        [os.environ["ECM_REMODEL_BIN"], "run", str(path), "--out", str(out), "--quiet"],
        check=True,
        capture_output=True,
    )
    ours = ecm.run(s, progress=False)
    written = ecm.Result.load(str(out))
    summary = json.loads((out / "summary.json").read_text())
    assert ours.summary["energy"] == summary["energy"]
    assert ours.summary["evaluations"] == summary["evaluations"]
    for key in ("densified_area_fraction", "tether", "min_j", "max_density_ratio", "cells"):
        assert ours.summary[key] == summary[key], key
    assert ours.summary["energy_parts"] == summary["energy_parts"]
    assert np.array_equal(ours.displacement, written.displacement)
    assert np.array_equal(ours.density_ratio, written.density_ratio)
    assert written.summary["scenario_sha256"] == summary["scenario_sha256"]


def test_ctrl_c_stops_a_run_with_keyboard_interrupt():
    import signal
    import sys
    import time

    code = (
        "import ecm_remodel as e\n"
        "try:\n"
        "    e.run(e.Scenario.preset('tether-pair'), progress=False)\n"
        "except KeyboardInterrupt as k:\n"
        "    print('interrupted:', k)\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    time.sleep(3.0)
    started = time.monotonic()
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=60)
    assert "interrupted: interrupted in load step" in out, err
    assert time.monotonic() - started < 30


@pytest.mark.skipif("ECM_REMODEL_BIN" not in os.environ, reason="the command line's path")
def test_the_landscape_is_the_command_lines(tmp_path):
    ours = ecm.landscape("bistable", "paper", stretches=[(0.2, 1.06), (1.0, 1.0)])
    csv = tmp_path / "s.csv"
    csv.write_text("l1,l2\n0.2,1.06\n1.0,1.0\n")
    out = subprocess.run(
        [os.environ["ECM_REMODEL_BIN"], "energy", "--json", "--stretches", str(csv)],
        check=True,
        capture_output=True,
        text=True,
    )
    assert ours == json.loads(out.stdout)
    assert len(ours["wells"]) >= 2
    with pytest.raises(ecm.InputError, match="fibre_law"):
        ecm.landscape(fibre_law="linear")


def test_a_sweep_returns_one_row_per_point_with_the_measures():
    spec = """
name = "two-contractions"
base = "single-particle"
[[axis]]
field = "contraction"
values = [10.0, 30.0]
[set]
mesh_scale = 2.0
"""
    rows = ecm.sweep(spec, progress=False, threads=2)
    assert [r["contraction"] for r in rows] == [10.0, 30.0]
    for r in rows:
        assert r["error"] == "" and r["converged"] and r["cells"] > 0
    alone = ecm.run(ecm.Scenario.preset("single-particle", mesh_scale=2.0, contraction=30.0), progress=False)
    assert rows[1]["energy"] == alone.summary["energy"]
    assert rows[0]["densified_area_fraction"] < rows[1]["densified_area_fraction"]
    with pytest.raises(ecm.InputError, match="contraction"):
        ecm.sweep(spec.replace("30.0", "300.0"), progress=False)
