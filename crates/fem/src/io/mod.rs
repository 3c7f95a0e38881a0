//! Results for ParaView and Python: one HDF5 file with the mesh and fields, and an XDMF
//! document over one or several of them (`xdmf`: the reference and deformed grids, a time
//! series where the states have times). P2 fields use XDMF's `Triangle_6` topology, whose node
//! order is the `Tri6` order of [`crate::Space`].
//!
//! HDF5 layout: `/mesh/vertices` (Nv×2), `/mesh/triangles` (M×3 vertex indices), `/mesh/nodes`
//! (Nn×2, vertices then P2 edge nodes), `/mesh/cells` (M×3 or M×6 node indices),
//! `/fields/displacement` (Nn×2), `/fields/deformed` (Nn×2), and per cell `/fields/det_F`,
//! `/fields/density_ratio`, `/fields/lambda1`, `/fields/lambda2`, `/fields/lambda2_direction`
//! (M×2, spatial), `/fields/phase` (index of the nearest well); the two vectors also as
//! `/fields/displacement_3d` and `/fields/lambda2_direction_3d` (z = 0), which the XDMF reads,
//! since ParaView's vector filters need three components. The attribute `degree` of `/mesh`
//! is 1 or 2; every dataset has text attributes `units` and `frame`, and the root the caller's
//! (a run's provenance).

use std::path::{Path, PathBuf};

use energy::principal_stretches;
use nalgebra::Matrix2;

use hdf5::types::VarLenUnicode;

use crate::error::FemError;
use crate::mesh::Mesh;
use crate::space::{Degree, Space};

mod xdmf;
pub use xdmf::XdmfState;

/// Per-cell fields evaluated at the cell centroid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CellFields {
    pub det_f: Vec<f64>,
    pub density_ratio: Vec<f64>,
    pub lambda1: Vec<f64>,
    pub lambda2: Vec<f64>,
    pub lambda2_direction: Vec<[f64; 2]>,
    /// Index into the `wells` the fields were computed with: the nearest in (λ1, λ2).
    pub phase: Vec<i32>,
}

impl CellFields {
    /// Fields of the deformation gradients `f` (one per cell), phases against `wells` (λ1, λ2).
    pub fn from_gradients(f: &[Matrix2<f64>], wells: &[(f64, f64)]) -> Self {
        let mut out = CellFields::default();
        for fc in f {
            let p = principal_stretches(fc);
            let j = fc.determinant();
            out.det_f.push(j);
            out.density_ratio.push(1.0 / j);
            out.lambda1.push(p.lambda1);
            out.lambda2.push(p.lambda2);
            out.lambda2_direction
                .push([p.spatial_dir2[0], p.spatial_dir2[1]]);
            let phase = wells
                .iter()
                .enumerate()
                .map(|(k, w)| (k, (w.0 - p.lambda1).hypot(w.1 - p.lambda2)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map_or(-1, |(k, _)| k as i32);
            out.phase.push(phase);
        }
        out
    }
}

/// What a results file holds, read back.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredFields {
    pub degree: Degree,
    pub vertices: Vec<[f64; 2]>,
    pub triangles: Vec<[usize; 3]>,
    pub nodes: Vec<[f64; 2]>,
    pub cells: Vec<Vec<usize>>,
    pub displacement: Vec<[f64; 2]>,
    pub det_f: Vec<f64>,
}

impl StoredFields {
    /// The file's straight mesh (vertices and cells; no boundary tags), for locating points
    /// and measuring cell fields.
    pub fn mesh(&self) -> Mesh {
        Mesh {
            vertices: self.vertices.clone(),
            triangles: self.triangles.clone(),
            boundary: Vec::new(),
        }
    }

    /// The space the file's displacement lives on, with the nodes as stored (curved ones
    /// included), and the displacement as two entries per node: what a [`crate::Sampler`]
    /// needs to evaluate a result anywhere.
    pub fn space(&self) -> Result<(Space, Vec<f64>), FemError> {
        let mesh = self.mesh();
        if let Some(bad) = self
            .triangles
            .iter()
            .flatten()
            .find(|&&v| v >= self.vertices.len())
        {
            return Err(FemError::Fields(format!(
                "mesh/triangles names vertex {bad} of {}",
                self.vertices.len()
            )));
        }
        let mut space = Space::new(&mesh, self.degree);
        let n = self.degree.nodes_per_cell();
        let matches = space.n_nodes() == self.nodes.len()
            && self.displacement.len() == self.nodes.len()
            && space.cell_nodes.len() == self.cells.len()
            && space
                .cell_nodes
                .iter()
                .zip(&self.cells)
                .all(|(a, b)| a[..n] == b[..]);
        if !matches {
            return Err(FemError::Fields(
                "mesh/nodes, mesh/cells and fields/displacement do not number the nodes as this version does".into(),
            ));
        }
        space.nodes = self.nodes.clone();
        let u = self.displacement.iter().flatten().copied().collect();
        Ok((space, u))
    }
}

/// An HDF5 error on `what` (a file or a dataset), kept as the source.
fn h5(what: impl std::fmt::Display) -> impl FnOnce(hdf5::Error) -> FemError {
    let what = what.to_string();
    move |source| FemError::Hdf5 { what, source }
}

/// An I/O error on `path`, kept as the source.
fn file_error(path: &Path) -> impl FnOnce(std::io::Error) -> FemError + '_ {
    move |source| FemError::File {
        path: path.to_path_buf(),
        source,
    }
}

/// A dataset's `units` and `frame` attributes: its unit ("length" in the scenario's units, "1"
/// for a ratio, "index" for numbering) and the configuration it is in ("reference",
/// "deformed", or "none" for a quantity of the deformation itself or a numbering).
type Meaning = (&'static str, &'static str);
const LENGTH_REFERENCE: Meaning = ("length", "reference");
const LENGTH_DEFORMED: Meaning = ("length", "deformed");
const INDEX: Meaning = ("index", "none");
const RATIO: Meaning = ("1", "none");

fn write_text_attribute(at: &hdf5::Location, name: &str, value: &str) -> Result<(), FemError> {
    let text: VarLenUnicode = value
        .parse()
        .map_err(|_| FemError::Fields(format!("attribute {name}: text with a NUL byte")))?;
    at.new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)
        .and_then(|a| a.write_scalar(&text))
        .map_err(h5(format!("attribute {name}")))
}

fn write_matrix<T: hdf5::H5Type + Copy>(
    g: &hdf5::Group,
    name: &str,
    (rows, cols): (usize, usize),
    data: &[T],
    (units, frame): Meaning,
) -> Result<(), FemError> {
    let ds = if cols == 1 {
        g.new_dataset::<T>().shape(rows).create(name)
    } else {
        g.new_dataset::<T>().shape((rows, cols)).create(name)
    }
    .map_err(h5(name))?;
    ds.write_raw(data).map_err(h5(name))?;
    write_text_attribute(&ds, "units", units)?;
    write_text_attribute(&ds, "frame", frame)
}

/// Two components per entry padded to three (z = 0), for ParaView's vector filters.
fn padded_3d(v: impl Iterator<Item = [f64; 2]>) -> Vec<f64> {
    v.flat_map(|p| [p[0], p[1], 0.0]).collect()
}

/// Writes `stem.h5` and `stem.xdmf` in `dir` (atomically: temporary names, then rename) and
/// returns their paths. `u` is the full displacement, two entries per space node; `root` are
/// text attributes of the file's root (provenance: version, scenario, date).
pub fn write_fields(
    dir: &Path,
    stem: &str,
    mesh: &Mesh,
    space: &Space,
    u: &[f64],
    cells: &CellFields,
    root: &[(&str, &str)],
) -> Result<(PathBuf, PathBuf), FemError> {
    let h5_path = write_fields_h5(dir, stem, mesh, space, u, cells, root)?;
    let xdmf_path = dir.join(format!("{stem}.xdmf"));
    write_xdmf(
        &xdmf_path,
        &[XdmfState::of(format!("{stem}.h5"), None, mesh, space)],
    )?;
    Ok((h5_path, xdmf_path))
}

/// Writes the XDMF document over `states` at `path` (atomically): a time series where they
/// have times ([`XdmfState`]).
pub fn write_xdmf(path: &Path, states: &[XdmfState]) -> Result<(), FemError> {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".tmp-{}-{name}", std::process::id()));
    std::fs::write(&tmp, xdmf::document(states)).map_err(file_error(&tmp))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        file_error(path)(e)
    })
}

/// Writes `stem.h5` alone (atomically) and returns its path: [`write_fields`] without the XDMF,
/// for a state that a time series describes.
pub fn write_fields_h5(
    dir: &Path,
    stem: &str,
    mesh: &Mesh,
    space: &Space,
    u: &[f64],
    cells: &CellFields,
    root: &[(&str, &str)],
) -> Result<PathBuf, FemError> {
    if u.len() != space.n_dofs() {
        return Err(FemError::Fields(format!(
            "displacement has {} entries, the space {}",
            u.len(),
            space.n_dofs()
        )));
    }
    let h5_name = format!("{stem}.h5");
    let h5_path = dir.join(&h5_name);
    let tmp_h5 = dir.join(format!(".tmp-{}-{h5_name}", std::process::id()));
    let result = (|| {
        let file = hdf5::File::create(&tmp_h5).map_err(h5(tmp_h5.display()))?;
        for (name, value) in root {
            write_text_attribute(&file, name, value)?;
        }
        write_mesh(&file, mesh, space)?;
        write_state(&file, space, u, cells)?;
        file.close().map_err(h5(tmp_h5.display()))
    })();
    match result.and_then(|()| std::fs::rename(&tmp_h5, &h5_path).map_err(file_error(&h5_path))) {
        Ok(()) => Ok(h5_path),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp_h5);
            Err(e)
        }
    }
}

fn flat2(v: &[[f64; 2]]) -> Vec<f64> {
    v.iter().flat_map(|p| *p).collect()
}

/// `/mesh`: vertices, triangles, the space's nodes and cells, and the degree.
fn write_mesh(file: &hdf5::File, mesh: &Mesh, space: &Space) -> Result<(), FemError> {
    let m = file.create_group("mesh").map_err(h5("mesh"))?;
    let (nv, nn, nc) = (mesh.vertices.len(), space.n_nodes(), mesh.triangles.len());
    let npc = space.degree.nodes_per_cell();
    write_matrix(
        &m,
        "vertices",
        (nv, 2),
        &flat2(&mesh.vertices),
        LENGTH_REFERENCE,
    )?;
    let tris: Vec<i64> = mesh
        .triangles
        .iter()
        .flat_map(|t| t.map(|v| v as i64))
        .collect();
    write_matrix(&m, "triangles", (nc, 3), &tris, INDEX)?;
    write_matrix(&m, "nodes", (nn, 2), &flat2(&space.nodes), LENGTH_REFERENCE)?;
    write_matrix(&m, "cells", (nc, npc), &space.cell_node_rows(), INDEX)?;
    let degree: i32 = if space.degree == Degree::P1 { 1 } else { 2 };
    m.new_attr::<i32>()
        .create("degree")
        .map_err(h5("mesh/degree"))?
        .write_scalar(&degree)
        .map_err(h5("mesh/degree"))
}

/// `/fields`: the displacement, the deformed nodes and the per-cell fields, with the vectors
/// also as three components.
fn write_state(
    file: &hdf5::File,
    space: &Space,
    u: &[f64],
    cells: &CellFields,
) -> Result<(), FemError> {
    let f = file.create_group("fields").map_err(h5("fields"))?;
    let nn = space.n_nodes();
    let nc = cells.det_f.len();
    write_matrix(&f, "displacement", (nn, 2), u, LENGTH_REFERENCE)?;
    let pairs = u.chunks(2).map(|c| [c[0], c[1]]);
    write_matrix(
        &f,
        "displacement_3d",
        (nn, 3),
        &padded_3d(pairs),
        LENGTH_REFERENCE,
    )?;
    let deformed = flat2(&space.deformed_nodes(u));
    write_matrix(&f, "deformed", (nn, 2), &deformed, LENGTH_DEFORMED)?;
    for (name, v) in [
        ("det_F", &cells.det_f),
        ("density_ratio", &cells.density_ratio),
        ("lambda1", &cells.lambda1),
        ("lambda2", &cells.lambda2),
    ] {
        if v.len() != nc {
            return Err(FemError::Fields(format!(
                "cell field {name} has {} values for {nc} cells",
                v.len()
            )));
        }
        write_matrix(&f, name, (nc, 1), v, RATIO)?;
    }
    let directions = &cells.lambda2_direction;
    if directions.len() != nc || cells.phase.len() != nc {
        return Err(FemError::Fields(format!(
            "cell fields lambda2_direction and phase have {} and {} values for {nc} cells",
            directions.len(),
            cells.phase.len()
        )));
    }
    let direction: Meaning = ("1", "deformed");
    write_matrix(
        &f,
        "lambda2_direction",
        (nc, 2),
        &flat2(directions),
        direction,
    )?;
    let padded = padded_3d(directions.iter().copied());
    write_matrix(&f, "lambda2_direction_3d", (nc, 3), &padded, direction)?;
    write_matrix(&f, "phase", (nc, 1), &cells.phase, INDEX)
}

fn read_matrix<T: hdf5::H5Type>(
    file: &hdf5::File,
    path: &str,
) -> Result<(Vec<T>, Vec<usize>), FemError> {
    let ds = file.dataset(path).map_err(h5(path))?;
    Ok((ds.read_raw::<T>().map_err(h5(path))?, ds.shape()))
}

/// Reads a results file back (mesh, space nodes and displacement), for resuming or
/// post-processing.
pub fn read_fields(path: &Path) -> Result<StoredFields, FemError> {
    let file = hdf5::File::open(path).map_err(h5(path.display()))?;
    let degree: i32 = file
        .group("mesh")
        .and_then(|g| g.attr("degree"))
        .and_then(|a| a.read_scalar())
        .map_err(h5("mesh/degree"))?;
    let degree = match degree {
        1 => Degree::P1,
        2 => Degree::P2,
        d => {
            return Err(FemError::Fields(format!(
                "mesh degree {d}: expected 1 or 2"
            )));
        }
    };
    let pairs = |v: Vec<f64>| v.chunks(2).map(|c| [c[0], c[1]]).collect::<Vec<_>>();
    let (v, _) = read_matrix::<f64>(&file, "mesh/vertices")?;
    let (t, _) = read_matrix::<i64>(&file, "mesh/triangles")?;
    let (nodes, _) = read_matrix::<f64>(&file, "mesh/nodes")?;
    let (cells, shape) = read_matrix::<i64>(&file, "mesh/cells")?;
    let (u, _) = read_matrix::<f64>(&file, "fields/displacement")?;
    let (det_f, _) = read_matrix::<f64>(&file, "fields/det_F")?;
    let npc = shape.get(1).copied().unwrap_or(3);
    Ok(StoredFields {
        degree,
        vertices: pairs(v),
        triangles: t
            .chunks(3)
            .map(|c| [c[0] as usize, c[1] as usize, c[2] as usize])
            .collect(),
        nodes: pairs(nodes),
        cells: cells
            .chunks(npc)
            .map(|c| c.iter().map(|&v| v as usize).collect())
            .collect(),
        displacement: pairs(u),
        det_f,
    })
}
