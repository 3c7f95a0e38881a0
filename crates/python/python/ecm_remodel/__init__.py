"""ecm_remodel: how contracting cells remodel the fibrous extracellular matrix.

The model of Grekas et al., "Cells exploit a phase transition to mechanically remodel the
fibrous extracellular matrix", J. R. Soc. Interface 18: 20200823 (2021), minimised by finite
elements; the same library as the ``ecm-remodel`` command line.

    >>> import ecm_remodel as ecm
    >>> s = ecm.Scenario.preset("tether-pair-fixed", mesh_scale=2.0)
    >>> r = ecm.run(s)                       # solved in this process, nothing written
    >>> r.summary["tether"], r.density_ratio.shape

- ``presets()``: the preset scenarios, (name, description) pairs.
- ``Scenario``: ``preset(name, **overrides)``, ``from_toml(text or path)``, ``to_toml()``,
  ``set(field, value)``; validated as the command line validates.
- ``run(scenario, out=None, progress=True, threads=None)``: a ``Result``; with ``out`` also the
  run directory ``ecm-remodel run --out OUT`` writes (``Result.run_dir``).
- ``Result``: ``load(run_dir)`` reads a run the command line wrote; ``nodes``, ``cells``,
  ``displacement``, ``deformed`` and the per-cell ``det_f``, ``density_ratio``, ``lambda1``,
  ``lambda2``, ``phase`` as read-only numpy arrays; ``summary`` (dict), ``steps`` (list of
  dicts), ``probe(points, frame)``; ``to_meshio(result)`` and ``to_pyvista(result)`` where
  meshio or pyvista is installed.
- ``strain_energy(f, preset)``: W and P = dW/dF over an (n, 2, 2) array of gradients.
- ``sweep(spec, progress=True, threads=None)``: a parameter study (the ``sweep`` command's
  spec), a list of rows; ``to_frame(rows)`` makes a pandas DataFrame of rows or steps.
- ``landscape(preset, fibre_law, stretches)``: the wells, the uniaxial curve and its stability,
  and the ellipticity test at given stretches, as ``ecm-remodel energy --json`` reports them.
- ``Error``, ``InputError`` (bad input, naming the field), ``RunError`` (a failed run).

Lengths are in the scenario's units, energies in the units of W; the output reference
(docs/guide/outputs.md) gives every key and field.
"""

from ._native import (
    Error,
    InputError,
    Result,
    RunError,
    Scenario,
    __version__,
    landscape,
    presets,
    run,
    strain_energy,
    sweep,
)

__all__ = [
    "Error",
    "InputError",
    "Result",
    "RunError",
    "Scenario",
    "__version__",
    "landscape",
    "presets",
    "run",
    "strain_energy",
    "sweep",
    "to_frame",
    "to_meshio",
    "to_pyvista",
]

FIELDS = ("det_f", "density_ratio", "lambda1", "lambda2", "phase")


def to_frame(rows):
    """A list of dicts (a sweep's rows, a result's steps) as a pandas DataFrame (pandas must be
    installed)."""
    import pandas

    return pandas.DataFrame(rows)


def to_meshio(result):
    """The result as a meshio.Mesh on the reference nodes, with the per-cell fields as cell
    data and the displacement as point data (meshio must be installed)."""
    import meshio

    kind = "triangle" if result.cells.shape[1] == 3 else "triangle6"
    cell_data = {name: [getattr(result, name)] for name in FIELDS}
    return meshio.Mesh(
        result.nodes,
        [(kind, result.cells)],
        point_data={"displacement": result.displacement},
        cell_data=cell_data,
    )


def to_pyvista(result, frame="reference"):
    """The result as a pyvista.UnstructuredGrid (pyvista must be installed): linear or
    quadratic triangles on the reference nodes (``frame="deformed"``: the deformed ones) in
    z = 0, the per-cell fields as cell data and the displacement as 3-component point data,
    so ``grid.warp_by_vector("displacement")`` and glyphs work as in ParaView."""
    import numpy as np
    import pyvista

    if frame not in ("reference", "deformed"):
        raise InputError(f"frame = {frame!r}: allowed 'reference' or 'deformed'")
    xy = result.nodes if frame == "reference" else result.deformed
    points = np.column_stack([xy, np.zeros(len(xy))])
    per_cell = result.cells.shape[1]
    # VTK's cell types: 5 the linear triangle, 22 the quadratic one (vertices, then the
    # mid-edge nodes of edges 0-1, 1-2, 2-0, the order the results file keeps).
    kind = pyvista.CellType.TRIANGLE if per_cell == 3 else pyvista.CellType.QUADRATIC_TRIANGLE
    cells = np.column_stack([np.full(len(result.cells), per_cell), result.cells]).ravel()
    grid = pyvista.UnstructuredGrid(cells, np.full(len(result.cells), kind, np.uint8), points)
    for name in FIELDS:
        grid.cell_data[name] = getattr(result, name)
    u = result.displacement
    grid.point_data["displacement"] = np.column_stack([u, np.zeros(len(u))])
    return grid
