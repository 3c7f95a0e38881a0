"""ecm_remodel: how contracting cells remodel the fibrous extracellular matrix.

The model of Grekas et al., "Cells exploit a phase transition to mechanically remodel the
fibrous extracellular matrix", J. R. Soc. Interface 18: 20200823 (2021), minimised by finite
elements; the same library as the ``ecm-remodel`` command line.

    >>> import ecm_remodel as ecm
    >>> s = ecm.Scenario.preset("tether-pair", mesh_scale=2.0)
    >>> r = ecm.run(s)                       # solved in this process, nothing written
    >>> r.summary["tether"], r.density_ratio.shape

- ``presets()``: the preset scenarios, (name, description) pairs.
- ``Scenario``: ``preset(name, **overrides)``, ``from_toml(text or path)``, ``to_toml()``,
  ``set(field, value)``; validated as the command line validates.
- ``run(scenario, progress=True, threads=None)``: a ``Result``.
- ``Result``: ``load(run_dir)`` reads a run the command line wrote; ``nodes``, ``cells``,
  ``displacement``, ``deformed`` and the per-cell ``det_f``, ``density_ratio``, ``lambda1``,
  ``lambda2``, ``phase`` as read-only numpy arrays; ``summary`` (dict), ``steps`` (list of
  dicts), ``probe(points, frame)``; ``to_meshio()`` where meshio is installed.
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
]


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
    cell_data = {
        name: [getattr(result, name)]
        for name in ("det_f", "density_ratio", "lambda1", "lambda2", "phase")
    }
    return meshio.Mesh(
        result.nodes,
        [(kind, result.cells)],
        point_data={"displacement": result.displacement},
        cell_data=cell_data,
    )
