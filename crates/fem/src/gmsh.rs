//! Import of Gmsh `.msh` meshes, ASCII formats 2.2 and 4.1, with physical groups.
//!
//! Triangles (types 2 and 9; of a 6-node triangle only its corners are kept: the mesh is
//! affine) become cells, oriented counter-clockwise; line elements (types 1 and 8) tag the
//! boundary edges they lie on with [`BoundaryTag::Physical`] of their physical group. Boundary
//! edges without a line element get `Physical(0)`.

use std::collections::HashMap;
use std::path::Path;

use crate::error::FemError;
use crate::mesh::{BoundaryEdge, BoundaryTag, Mesh, signed_area};

/// A Gmsh mesh with its physical group names (dimension, tag, name).
#[derive(Debug, Clone, PartialEq)]
pub struct GmshMesh {
    pub mesh: Mesh,
    pub physical_names: Vec<(i32, i32, String)>,
}

struct Lines<'a> {
    it: std::iter::Enumerate<std::str::Lines<'a>>,
    line: usize,
}

impl<'a> Lines<'a> {
    fn next(&mut self) -> Result<&'a str, FemError> {
        match self.it.next() {
            Some((k, l)) => {
                self.line = k + 1;
                Ok(l.trim())
            }
            None => Err(FemError::Gmsh {
                line: self.line + 1,
                message: "unexpected end of file".into(),
            }),
        }
    }
    fn err(&self, message: impl Into<String>) -> FemError {
        FemError::Gmsh {
            line: self.line,
            message: message.into(),
        }
    }
    fn numbers<T: std::str::FromStr>(&mut self) -> Result<Vec<T>, FemError> {
        let l = self.next()?;
        l.split_whitespace()
            .map(|w| {
                w.parse::<T>()
                    .map_err(|_| self.err(format!("`{w}` is not a number")))
            })
            .collect()
    }
    fn expect(&mut self, tag: &str) -> Result<(), FemError> {
        let l = self.next()?;
        if l == tag {
            Ok(())
        } else {
            Err(self.err(format!("expected {tag}, found `{l}`")))
        }
    }
}

/// Corner count of the element types we read: (triangle?, corners), or None to skip.
fn element_kind(t: i32) -> Option<(bool, usize, usize)> {
    // (is_triangle, corners used, total nodes)
    match t {
        1 => Some((false, 2, 2)),
        8 => Some((false, 2, 3)),
        2 => Some((true, 3, 3)),
        9 => Some((true, 3, 6)),
        _ => None,
    }
}

fn node_count(t: i32) -> Option<usize> {
    Some(match t {
        1 => 2,
        2 => 3,
        3 => 4,
        4 => 4,
        8 => 3,
        9 => 6,
        15 => 1,
        _ => return None,
    })
}

pub fn read_gmsh(path: &Path) -> Result<GmshMesh, FemError> {
    let text = std::fs::read_to_string(path).map_err(|source| FemError::File {
        path: path.to_path_buf(),
        source,
    })?;
    parse_gmsh(&text)
}

/// An element read: (is a triangle, physical tag, corner node ids).
type Element = (bool, i32, Vec<i64>);

pub fn parse_gmsh(text: &str) -> Result<GmshMesh, FemError> {
    let mut lines = Lines {
        it: text.lines().enumerate(),
        line: 0,
    };
    let mut version = 0.0;
    let mut names = Vec::new();
    let mut nodes: HashMap<i64, [f64; 2]> = HashMap::new();
    let mut elements: Vec<Element> = Vec::new();
    let mut entity_physical: HashMap<(i32, i32), i32> = HashMap::new();
    loop {
        let section = match lines.it.next() {
            None => break,
            Some((k, l)) => {
                lines.line = k + 1;
                l.trim()
            }
        };
        match section {
            "" => continue,
            "$MeshFormat" => version = read_format(&mut lines)?,
            "$PhysicalNames" => read_physical_names(&mut lines, &mut names)?,
            "$Entities" => read_entities(&mut lines, &mut entity_physical)?,
            "$Nodes" => read_nodes(&mut lines, version, &mut nodes)?,
            "$Elements" => read_elements(&mut lines, version, &entity_physical, &mut elements)?,
            s if s.starts_with('$') => {
                // Skip sections we do not read.
                let end = format!("$End{}", &s[1..]);
                while lines.next()? != end {}
            }
            other => return Err(lines.err(format!("unexpected `{other}`"))),
        }
    }
    if version == 0.0 {
        return Err(FemError::Gmsh {
            line: 1,
            message: "no $MeshFormat section".into(),
        });
    }
    mesh_of(&elements, &nodes, names)
}

/// `$MeshFormat`: the version, ASCII 2.2 or 4.1 only.
fn read_format(lines: &mut Lines) -> Result<f64, FemError> {
    let l = lines.next()?;
    let w: Vec<&str> = l.split_whitespace().collect();
    let version: f64 = w
        .first()
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| lines.err("bad version"))?;
    if w.get(1) != Some(&"0") {
        return Err(lines.err("binary .msh files are not supported: save as ASCII"));
    }
    if !(2.0..3.0).contains(&version) && !(4.0..5.0).contains(&version) {
        return Err(lines.err(format!("format {version}: only 2.2 and 4.1 are read")));
    }
    lines.expect("$EndMeshFormat")?;
    Ok(version)
}

/// `$PhysicalNames`: (dimension, tag, name) of each.
fn read_physical_names(
    lines: &mut Lines,
    names: &mut Vec<(i32, i32, String)>,
) -> Result<(), FemError> {
    let n: Vec<usize> = lines.numbers()?;
    for _ in 0..n[0] {
        let l = lines.next()?;
        let mut w = l.splitn(3, char::is_whitespace);
        let dim = w
            .next()
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| lines.err("bad physical name"))?;
        let tag = w
            .next()
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| lines.err("bad physical name"))?;
        let name = w.next().unwrap_or("").trim().trim_matches('"').to_string();
        names.push((dim, tag, name));
    }
    lines.expect("$EndPhysicalNames")?;
    Ok(())
}

/// `$Entities` (format 4): the first physical tag of each entity.
fn read_entities(
    lines: &mut Lines,
    entity_physical: &mut HashMap<(i32, i32), i32>,
) -> Result<(), FemError> {
    let c: Vec<usize> = lines.numbers()?;
    for (dim, &count) in c.iter().enumerate().take(4) {
        for _ in 0..count {
            let w: Vec<f64> = lines.numbers()?;
            let tag = w[0] as i32;
            // Points: tag x y z nphys phys...; others: tag 6 bbox values nphys phys...
            let at = if dim == 0 { 4 } else { 7 };
            let nphys = *w.get(at).ok_or_else(|| lines.err("short entity line"))? as usize;
            if nphys > 0 {
                entity_physical.insert((dim as i32, tag), w[at + 1] as i32);
            }
        }
    }
    lines.expect("$EndEntities")?;
    Ok(())
}

/// `$Nodes`: id and (x, y) of each node.
fn read_nodes(
    lines: &mut Lines,
    version: f64,
    nodes: &mut HashMap<i64, [f64; 2]>,
) -> Result<(), FemError> {
    if version < 4.0 {
        let n: Vec<usize> = lines.numbers()?;
        for _ in 0..n[0] {
            let w: Vec<f64> = lines.numbers()?;
            if w.len() < 3 {
                return Err(lines.err("node line needs id x y [z]"));
            }
            nodes.insert(w[0] as i64, [w[1], w[2]]);
        }
    } else {
        let h: Vec<usize> = lines.numbers()?;
        for _ in 0..h[0] {
            let b: Vec<i64> = lines.numbers()?;
            if b.get(2) == Some(&1) {
                return Err(lines.err("parametric node blocks are not supported"));
            }
            let count =
                *b.get(3)
                    .ok_or_else(|| lines.err("short node block header"))? as usize;
            let mut ids = Vec::with_capacity(count);
            for _ in 0..count {
                ids.push(lines.numbers::<i64>()?[0]);
            }
            for id in ids {
                let w: Vec<f64> = lines.numbers()?;
                nodes.insert(id, [w[0], w[1]]);
            }
        }
    }
    lines.expect("$EndNodes")?;
    Ok(())
}

/// `$Elements`: the lines and triangles, with their physical tag and corner node ids; other types are skipped.
fn read_elements(
    lines: &mut Lines,
    version: f64,
    entity_physical: &HashMap<(i32, i32), i32>,
    elements: &mut Vec<Element>,
) -> Result<(), FemError> {
    if version < 4.0 {
        let n: Vec<usize> = lines.numbers()?;
        for _ in 0..n[0] {
            let w: Vec<i64> = lines.numbers()?;
            let t = w[1] as i32;
            let ntags = w[2] as usize;
            let nn = node_count(t)
                .ok_or_else(|| lines.err(format!("element type {t} is not supported")))?;
            if w.len() != 3 + ntags + nn {
                return Err(lines.err(format!("element of type {t} needs {nn} nodes")));
            }
            if let Some((tri, corners, _)) = element_kind(t) {
                let phys = if ntags > 0 { w[3] as i32 } else { 0 };
                elements.push((tri, phys, w[3 + ntags..3 + ntags + corners].to_vec()));
            }
        }
    } else {
        let h: Vec<usize> = lines.numbers()?;
        for _ in 0..h[0] {
            let b: Vec<i32> = lines.numbers()?;
            let (dim, tag, t, count) = (b[0], b[1], b[2], b[3] as usize);
            let phys = entity_physical.get(&(dim, tag)).copied().unwrap_or(0);
            let nn = node_count(t)
                .ok_or_else(|| lines.err(format!("element type {t} is not supported")))?;
            for _ in 0..count {
                let w: Vec<i64> = lines.numbers()?;
                if w.len() != 1 + nn {
                    return Err(lines.err(format!("element of type {t} needs {nn} nodes")));
                }
                if let Some((tri, corners, _)) = element_kind(t) {
                    elements.push((tri, phys, w[1..1 + corners].to_vec()));
                }
            }
        }
    }
    lines.expect("$EndElements")?;
    Ok(())
}

/// The mesh of the triangles read: nodes used by triangles, numbered in order of first use,
/// counter-clockwise cells, and boundary edges tagged by the line elements on them.
fn mesh_of(
    elements: &[Element],
    nodes: &HashMap<i64, [f64; 2]>,
    names: Vec<(i32, i32, String)>,
) -> Result<GmshMesh, FemError> {
    // Keep only nodes used by triangles, numbered in order of first use.
    let mut index: HashMap<i64, usize> = HashMap::new();
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (tri, _, ids) in elements {
        if !tri {
            continue;
        }
        let mut t = [0usize; 3];
        for (k, id) in ids.iter().enumerate() {
            let p = *nodes.get(id).ok_or_else(|| FemError::Gmsh {
                line: 0,
                message: format!("element refers to missing node {id}"),
            })?;
            t[k] = *index.entry(*id).or_insert_with(|| {
                vertices.push(p);
                vertices.len() - 1
            });
        }
        let a = signed_area(t.map(|v| vertices[v]));
        if a == 0.0 {
            return Err(FemError::Gmsh {
                line: 0,
                message: format!("degenerate triangle {ids:?}"),
            });
        }
        if a < 0.0 {
            t.swap(1, 2);
        }
        triangles.push(t);
    }
    if triangles.is_empty() {
        return Err(FemError::Gmsh {
            line: 0,
            message: "no triangles (types 2 or 9) in the file".into(),
        });
    }
    let mut line_tag: HashMap<[usize; 2], i32> = HashMap::new();
    for (tri, phys, ids) in elements {
        if *tri {
            continue;
        }
        if let (Some(&a), Some(&b)) = (index.get(&ids[0]), index.get(&ids[1])) {
            line_tag.insert([a.min(b), a.max(b)], *phys);
        }
    }
    let mut count: HashMap<[usize; 2], u8> = HashMap::new();
    for t in &triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry([a.min(b), a.max(b)]).or_default() += 1;
        }
    }
    let mut boundary = Vec::new();
    for (ti, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let key = [a.min(b), a.max(b)];
            if count[&key] == 1 {
                let tag = BoundaryTag::Physical(line_tag.get(&key).copied().unwrap_or(0));
                boundary.push(BoundaryEdge {
                    vertices: [a, b],
                    triangle: ti,
                    tag,
                });
            }
        }
    }
    let mesh = Mesh {
        vertices,
        triangles,
        boundary,
    };
    mesh.check().map_err(|m| FemError::Gmsh {
        line: 0,
        message: m,
    })?;
    Ok(GmshMesh {
        mesh,
        physical_names: names,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../data/gmsh")
            .join(name)
    }

    #[test]
    fn both_formats_give_the_same_tagged_square() {
        for file in ["square_v2.msh", "square_v4.msh"] {
            let g = read_gmsh(&data(file)).unwrap();
            let m = &g.mesh;
            assert_eq!(
                (m.vertices.len(), m.triangles.len(), m.boundary.len()),
                (5, 4, 4),
                "{file}"
            );
            assert!((m.quality().area - 1.0).abs() < 1e-14);
            for (tag, (a, b)) in [(1, ([0.0, 0.0], [1.0, 0.0])), (3, ([1.0, 1.0], [0.0, 1.0]))] {
                let e: Vec<_> = m.boundary_with(BoundaryTag::Physical(tag)).collect();
                assert_eq!(e.len(), 1, "{file} tag {tag}");
                let mut got = [m.vertices[e[0].vertices[0]], m.vertices[e[0].vertices[1]]];
                got.sort_by(|p, q| p.partial_cmp(q).unwrap());
                let mut want = [a, b];
                want.sort_by(|p, q| p.partial_cmp(q).unwrap());
                assert_eq!(got, want, "{file} tag {tag}");
            }
            assert!(
                g.physical_names
                    .iter()
                    .any(|(d, t, n)| *d == 2 && *t == 10 && n == "matrix")
            );
        }
    }

    #[test]
    fn malformed_files_say_where() {
        let e = parse_gmsh("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 x 0\n$EndNodes\n")
            .unwrap_err();
        assert!(
            e.to_string().contains("line 6") && e.to_string().contains("`x`"),
            "{e}"
        );
        let e = parse_gmsh("$MeshFormat\n2.2 1 8\n$EndMeshFormat\n").unwrap_err();
        assert!(e.to_string().contains("binary"), "{e}");
        let e = parse_gmsh("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n").unwrap_err();
        assert!(e.to_string().contains("no triangles"), "{e}");
    }
}
