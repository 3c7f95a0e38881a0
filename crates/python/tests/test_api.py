"""The Python package against the library and the command line: the same values, the same
validation, owned read-only arrays."""

import gc
import json
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import ecm_remodel as ecm

EXAMPLES = pathlib.Path(__file__).resolve().parents[3] / "examples"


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


def _default_sigint():
    """In the child before it starts: SIGINT back to its default. A job started in the
    background of a non-interactive shell (`.ci/run &`) inherits SIGINT ignored, and Python
    then installs no KeyboardInterrupt handler, so Ctrl-C would do nothing."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_stops_a_run_with_keyboard_interrupt():
    import signal
    import sys
    import time

    code = (
        "import ecm_remodel as e\n"
        "try:\n"
        "    e.run(e.Scenario.preset('tether-pair-fixed'), progress=False)\n"
        "except KeyboardInterrupt as k:\n"
        "    print('interrupted:', k)\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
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


def test_run_with_out_writes_the_command_lines_run_directory(tmp_path):
    s = coarse()
    out = tmp_path / "run"
    r = ecm.run(s, out=out, progress=False)
    assert pathlib.Path(r.run_dir) == out
    for name in ("summary.json", "fields.h5", "fields.xdmf", "density.png", "scenario.toml", "steps.csv"):
        assert (out / name).is_file(), name
    assert not (tmp_path / ".run.partial").exists()
    # summary.json is the result's summary, and the fields read back are the result's own.
    summary = json.loads((out / "summary.json").read_text())
    assert summary == r.summary
    again = ecm.Result.load(str(out))
    assert pathlib.Path(again.run_dir) == out
    assert np.array_equal(again.displacement, r.displacement)
    assert np.array_equal(again.density_ratio, r.density_ratio)
    assert ecm.Scenario.from_toml(str(out / "scenario.toml")).to_toml() == s.to_toml()
    # A directory that is not a run's is never replaced, as on the command line.
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    with pytest.raises(ecm.InputError, match="^out = .*mine: .*not a run's"):
        ecm.run(s, out=mine, progress=False)
    assert (mine / "notes.txt").read_text() == "keep"


@pytest.mark.skipif("ECM_REMODEL_BIN" not in os.environ, reason="the command line's path")
def test_ctrl_c_with_out_leaves_a_checkpoint_the_command_line_resumes(tmp_path):
    import signal
    import sys
    import time

    out = tmp_path / "run"
    code = (
        "import sys, ecm_remodel as e\n"
        "s = e.Scenario.preset('tether-pair-fixed', mesh_scale=2.0).set('loading.steps', 4)\n"
        "try:\n"
        "    e.run(s, out=sys.argv[1], progress=False)\n"
        "except KeyboardInterrupt as k:\n"
        "    print('interrupted:', k)\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code, str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
    )
    staging = tmp_path / ".run.partial"
    # Interrupted once the first load step's checkpoint is there.
    deadline = time.monotonic() + 120
    while not (staging / "checkpoint.json").exists() and time.monotonic() < deadline:
        assert child.poll() is None, child.communicate()
        time.sleep(0.1)
    child.send_signal(signal.SIGINT)
    stdout, err = child.communicate(timeout=120)
    assert "interrupted:" in stdout and "--resume" in stdout, (stdout, err)
    assert not out.exists()
    stopped = json.loads((staging / "summary.json").read_text())
    assert stopped["converged"] is False and "interrupted" in stopped["stopped"]
    resumed = subprocess.run(
        [os.environ["ECM_REMODEL_BIN"], "run", "--resume", str(out), "--quiet"],
        capture_output=True,
        text=True,
    )
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] and len(summary["steps"]) == 4


def test_to_pyvista_gives_the_grid_paraview_would_show():
    pyvista = pytest.importorskip("pyvista")
    r = ecm.run(coarse().set("discretisation.degree", "p2"), progress=False)
    grid = ecm.to_pyvista(r)
    assert grid.n_cells == len(r.cells) and grid.n_points == len(r.nodes)
    assert set(grid.celltypes) == {pyvista.CellType.QUADRATIC_TRIANGLE}
    assert np.array_equal(grid.cell_data["density_ratio"], r.density_ratio)
    assert grid.point_data["displacement"].shape == (len(r.nodes), 3)
    # Warped by the displacement, the grid is the deformed one.
    warped = grid.warp_by_vector("displacement")
    assert np.allclose(warped.points[:, :2], r.deformed)
    assert np.allclose(ecm.to_pyvista(r, frame="deformed").points[:, :2], r.deformed)
    # VTK's own edges of the quadratic cells: each edge's third node is the mid-edge node of
    # its two vertices (on the chord, or near it on a curved particle edge). Mid-edge nodes in
    # another order would put it half an edge away.
    worst = 0.0
    for i in range(0, grid.n_cells, max(1, grid.n_cells // 200)):
        for edge in grid.get_cell(i).edges:
            p, q, mid = (r.nodes[k] for k in edge.point_ids)
            worst = max(worst, np.linalg.norm(mid - (p + q) / 2) / np.linalg.norm(q - p))
    assert worst < 0.05, worst
    with pytest.raises(ecm.InputError, match="frame"):
        ecm.to_pyvista(r, frame="current")


@pytest.mark.skipif(shutil.which("pvpython") is None or shutil.which("xvfb-run") is None,
                    reason="ParaView's pvpython and xvfb-run (Debian: paraview, python3-paraview, xvfb)")
def test_paraview_reads_every_time_of_a_run_with_adaptive_cycles(tmp_path):
    # Two load steps saved, then two adaptive cycles: four times on three meshes.
    s = coarse("smooth-pair")
    for field, value in [("loading.steps", 2), ("loading.save_steps", True),
                         ("discretisation.adaptive_cycles", 2)]:
        s.set(field, value)
    r = ecm.run(s, out=tmp_path / "run", progress=False)
    count = (
        "import sys\nfrom paraview import simple as pv\n"
        "r = pv.XDMFReader(FileNames=[sys.argv[1]])\nr.UpdatePipelineInformation()\n"
        "r.GridStatus = [g for g in r.GridStatus.Available if g.split('[')[0] == 'deformed']\n"
        "for t in r.TimestepValues:\n"
        "    r.UpdatePipeline(t)\n"
        "    print(t, r.GetDataInformation().GetNumberOfCells(), r.CellData['density_ratio'].GetRange()[1])\n"
    )
    script = tmp_path / "count.py"
    script.write_text(count)
    seen = subprocess.run(["xvfb-run", "-a", "pvpython", str(script), str(tmp_path / "run" / "fields.xdmf")],
                          capture_output=True, text=True, timeout=300)
    rows = [line.split() for line in seen.stdout.splitlines() if line[:1].isdigit()]
    cycles = r.summary["adaptive_cycles"]
    assert [float(t) for t, _, _ in rows] == [1.0, 2.0, 3.0, 4.0], seen.stderr
    cells = [int(n) for _, n, _ in rows]
    assert cells[0] == cells[1] < cells[2] == cycles[0]["cells"] < cells[3] == len(r.cells)
    assert float(rows[3][2]) == pytest.approx(r.density_ratio.max(), rel=1e-12)
    pictures = subprocess.run(
        ["xvfb-run", "-a", "pvpython", str(EXAMPLES / "paraview" / "density.py"), str(tmp_path / "run"),
         "--every-time", "--out", str(tmp_path / "d.png")], capture_output=True, text=True, timeout=300)
    assert pictures.returncode == 0, pictures.stderr
    assert sorted(p.name for p in tmp_path.glob("d.*.png")) == [f"d.{k:04d}.png" for k in range(4)]


def test_a_second_run_into_a_directory_being_written_is_refused(tmp_path):
    import threading
    import time

    out = tmp_path / "run"
    s = ecm.Scenario.preset("tether-pair-fixed", mesh_scale=2.0).set("loading.steps", 4)
    first = threading.Thread(target=lambda: ecm.run(s, out=out, progress=False))
    first.start()
    lock = tmp_path / ".run.partial" / "run.lock"
    deadline = time.monotonic() + 60
    while not lock.exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    # The lock is this process's own, held by the run on the other thread.
    with pytest.raises(ecm.InputError, match="another run .* is writing there"):
        ecm.run(coarse(), out=out, progress=False)
    first.join()
    assert json.loads((out / "summary.json").read_text())["converged"]
