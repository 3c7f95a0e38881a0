//! XDMF documents over results files, as ParaView's XDMF readers open them: two grids of the
//! same cells, the reference configuration (geometry `/mesh/nodes`) and the deformed one
//! (`/fields/deformed`), each a temporal collection where there are several states.

use crate::mesh::Mesh;
use crate::space::{Degree, Space};

/// One state an XDMF document describes: the results file it is in (a path relative to the
/// document's directory), its time where the document is a time series, and its sizes.
#[derive(Debug, Clone, PartialEq)]
pub struct XdmfState {
    pub h5: String,
    pub time: Option<f64>,
    pub degree: Degree,
    pub nodes: usize,
    pub cells: usize,
}

impl XdmfState {
    /// The state of `space` on `mesh` in the results file `h5`.
    pub fn of(h5: String, time: Option<f64>, mesh: &Mesh, space: &Space) -> Self {
        Self {
            h5,
            time,
            degree: space.degree,
            nodes: space.n_nodes(),
            cells: mesh.triangles.len(),
        }
    }
}

/// The document: for one state without a time, the two grids; otherwise the two grids as
/// temporal collections over the states, in order.
pub(crate) fn document(states: &[XdmfState]) -> String {
    let body = match states {
        [one] if one.time.is_none() => {
            grid(one, "reference", "/mesh/nodes", "    ")
                + &grid(one, "deformed", "/fields/deformed", "    ")
        }
        _ => ["reference", "deformed"]
            .into_iter()
            .zip(["/mesh/nodes", "/fields/deformed"])
            .map(|(name, geometry)| {
                let grids: String = states
                    .iter()
                    .map(|s| grid(s, name, geometry, "      "))
                    .collect();
                format!(
                    "    <Grid Name=\"{name}\" GridType=\"Collection\" CollectionType=\"Temporal\">\n{grids}    </Grid>\n"
                )
            })
            .collect(),
    };
    format!(
        "<?xml version=\"1.0\"?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n{body}  </Domain>\n</Xdmf>\n"
    )
}

/// One uniform grid of state `s`, indented by `pad`.
fn grid(s: &XdmfState, name: &str, geometry: &str, pad: &str) -> String {
    let (nn, nc) = (s.nodes, s.cells);
    let (topology, npc) = match s.degree {
        Degree::P1 => ("Triangle", 3),
        Degree::P2 => ("Triangle_6", 6),
    };
    let item = |path: &str, dims: String, ty: &str, prec: u8| {
        format!(
            "<DataItem Format=\"HDF\" Dimensions=\"{dims}\" NumberType=\"{ty}\" Precision=\"{prec}\">{}:{path}</DataItem>",
            s.h5
        )
    };
    let attribute = |name: &str, kind: &str, center: &str, data: String| {
        format!(
            "{pad}  <Attribute Name=\"{name}\" AttributeType=\"{kind}\" Center=\"{center}\">\n{pad}    {data}\n{pad}  </Attribute>\n"
        )
    };
    let mut attrs = attribute(
        "displacement",
        "Vector",
        "Node",
        item("/fields/displacement_3d", format!("{nn} 3"), "Float", 8),
    );
    for field in ["det_F", "density_ratio", "lambda1", "lambda2"] {
        let path = format!("/fields/{field}");
        attrs += &attribute(
            field,
            "Scalar",
            "Cell",
            item(&path, format!("{nc}"), "Float", 8),
        );
    }
    attrs += &attribute(
        "lambda2_direction",
        "Vector",
        "Cell",
        item(
            "/fields/lambda2_direction_3d",
            format!("{nc} 3"),
            "Float",
            8,
        ),
    );
    attrs += &attribute(
        "phase",
        "Scalar",
        "Cell",
        item("/fields/phase", format!("{nc}"), "Int", 4),
    );
    let time = s
        .time
        .map(|t| format!("{pad}  <Time Value=\"{}\"/>\n", energy::number(t)))
        .unwrap_or_default();
    format!(
        "{pad}<Grid Name=\"{name}\" GridType=\"Uniform\">\n{time}{pad}  <Topology TopologyType=\"{topology}\" NumberOfElements=\"{nc}\">\n{pad}    {}\n{pad}  </Topology>\n{pad}  <Geometry GeometryType=\"XY\">\n{pad}    {}\n{pad}  </Geometry>\n{attrs}{pad}</Grid>\n",
        item("/mesh/cells", format!("{nc} {npc}"), "Int", 8),
        item(geometry, format!("{nn} 2"), "Float", 8),
    )
}
