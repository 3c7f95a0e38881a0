//! HDF5/XDMF output read back, and the space it was written from rebuilt.

use fem::io::{CellFields, XdmfState, read_fields, write_fields, write_fields_h5, write_xdmf};
use fem::{Circle, Degree, EnergyFunctional, Geometry, MeshSizing, Space, mesh_geometry};

#[test]
fn fields_round_trip_through_hdf5_and_the_xdmf_names_them() {
    let g = Geometry::disk_with_holes(
        5.0,
        vec![Circle {
            centre: [0.0, 0.0],
            radius: 1.0,
        }],
    );
    let mesh = mesh_geometry(&g, &MeshSizing::uniform(0.8)).unwrap();
    let dir = std::env::temp_dir().join(format!("fem-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for degree in [Degree::P1, Degree::P2] {
        let space = Space::curved(&mesh, degree, &g);
        let u: Vec<f64> = (0..space.n_dofs())
            .map(|i| 0.01 * (i as f64).sin())
            .collect();
        let f = EnergyFunctional::builder(&mesh, &space, energy::presets::monostable())
            .build()
            .unwrap();
        let fields = CellFields::from_gradients(
            &f.cell_deformation_gradients(&u),
            &[(1.0, 1.0), (0.2, 1.06)],
        );
        let root = [("program", "test"), ("scenario", "name = 'x'\n")];
        let (h5, xdmf) = write_fields(&dir, "fields", &mesh, &space, &u, &fields, &root).unwrap();
        let file = hdf5::File::open(&h5).unwrap();
        let text = |at: &hdf5::Location, name: &str| -> String {
            at.attr(name)
                .unwrap()
                .read_scalar::<hdf5::types::VarLenUnicode>()
                .unwrap()
                .to_string()
        };
        assert_eq!(text(&file, "scenario"), "name = 'x'\n");
        let deformed = file.dataset("fields/deformed").unwrap();
        assert_eq!(
            (
                text(&deformed, "units").as_str(),
                text(&deformed, "frame").as_str()
            ),
            ("length", "deformed")
        );
        drop(file);
        let back = read_fields(&h5).unwrap();
        assert_eq!(back.degree, degree);
        assert_eq!(back.vertices, mesh.vertices);
        assert_eq!(back.triangles, mesh.triangles);
        assert_eq!(back.nodes, space.nodes);
        assert_eq!(back.cells.len(), mesh.triangles.len());
        assert_eq!(
            back.cells[7],
            space.cell_nodes[7][..degree.nodes_per_cell()].to_vec()
        );
        let flat: Vec<f64> = back.displacement.iter().flat_map(|p| *p).collect();
        assert_eq!(flat, u);
        assert_eq!(back.det_f, fields.det_f);
        // The space rebuilt from the file, curved nodes and all, for sampling a result.
        let (stored, stored_u) = back.space().unwrap();
        assert_eq!(stored.nodes, space.nodes);
        assert_eq!(stored.cell_nodes, space.cell_nodes);
        assert_eq!(stored_u, u);
        let mut wrong = back.clone();
        wrong.cells[3].swap(0, 1);
        assert!(wrong.space().is_err());
        let text = std::fs::read_to_string(&xdmf).unwrap();
        let topology = if degree == Degree::P1 {
            "\"Triangle\""
        } else {
            "\"Triangle_6\""
        };
        assert!(text.contains(topology) && text.contains("fields.h5:/fields/deformed"));
        assert!(text.contains("density_ratio") && text.contains("lambda2_direction"));
        // No temporary files left behind.
        assert!(
            std::fs::read_dir(&dir).unwrap().all(|e| !e
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with(".tmp"))
        );
    }
}

#[test]
fn a_failed_read_keeps_the_error_that_failed_it() {
    use std::error::Error;
    let dir = std::env::temp_dir().join(format!("fem-io-missing-{}", std::process::id()));
    let e = fem::gmsh::read_gmsh(&dir.join("nowhere.msh")).unwrap_err();
    match &e {
        fem::FemError::File { path, source } => {
            assert!(path.ends_with("nowhere.msh"));
            assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
        }
        other => panic!("not a file error: {other}"),
    }
    assert!(e.source().is_some());
    let e = read_fields(&dir.join("nowhere.h5")).unwrap_err();
    assert!(matches!(e, fem::FemError::Hdf5 { .. }), "{e}");
    assert!(e.source().is_some_and(|s| !s.to_string().is_empty()));
}

/// Every HDF5 reference of an XDMF document resolved as a reader would: the file beside the
/// document, the dataset, its shape against `Dimensions`, its type against `NumberType` and
/// `Precision`; every vector with three components; every dataset with its units and frame.
/// Returns each grid collection's times.
fn check_xdmf(path: &std::path::Path) -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let dir = path.parent().unwrap();
    for item in doc.descendants().filter(|n| n.has_tag_name("DataItem")) {
        assert_eq!(item.attribute("Format"), Some("HDF"));
        let (file, dataset) = item.text().unwrap().trim().split_once(':').unwrap();
        let file = hdf5::File::open(dir.join(file)).unwrap();
        let ds = file
            .dataset(dataset)
            .unwrap_or_else(|e| panic!("{dataset}: {e}"));
        let dims: Vec<usize> = item
            .attribute("Dimensions")
            .unwrap()
            .split_whitespace()
            .map(|d| d.parse().unwrap())
            .collect();
        assert_eq!(ds.shape(), dims, "{dataset}");
        let precision: usize = item.attribute("Precision").unwrap().parse().unwrap();
        assert_eq!(ds.dtype().unwrap().size(), precision, "{dataset}");
        let float = ds.dtype().unwrap().is::<f64>();
        assert_eq!(
            item.attribute("NumberType") == Some("Float"),
            float,
            "{dataset}"
        );
        for a in ["units", "frame"] {
            assert!(ds.attr(a).is_ok(), "{dataset} has no {a}");
        }
        let parent = item.parent_element().unwrap();
        if parent.attribute("AttributeType") == Some("Vector") {
            assert_eq!(dims[1], 3, "{dataset}: vectors have three components");
        }
    }
    doc.descendants()
        .filter(|n| n.attribute("CollectionType") == Some("Temporal"))
        .map(|c| {
            let times = c
                .children()
                .filter(|g| g.has_tag_name("Grid"))
                .map(|g| {
                    let t = g.children().find(|t| t.has_tag_name("Time")).unwrap();
                    t.attribute("Value").unwrap().parse().unwrap()
                })
                .collect();
            (c.attribute("Name").unwrap().to_string(), times)
        })
        .collect()
}

#[test]
fn the_xdmf_documents_resolve_in_their_hdf5_files_and_a_series_has_increasing_times() {
    let g = Geometry::disk_with_holes(
        5.0,
        vec![Circle {
            centre: [0.0, 0.0],
            radius: 1.0,
        }],
    );
    let dir = std::env::temp_dir().join(format!("fem-xdmf-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("steps/001")).unwrap();
    let mut states = Vec::new();
    // Two states on different meshes, as a run's steps and its adaptive final state are.
    for (k, (h, sub)) in [(0.9, "steps/001"), (0.6, ".")].into_iter().enumerate() {
        let mesh = mesh_geometry(&g, &MeshSizing::uniform(h)).unwrap();
        let space = Space::curved(&mesh, Degree::P2, &g);
        let u: Vec<f64> = (0..space.n_dofs())
            .map(|i| 0.01 * (i as f64).cos())
            .collect();
        let f = EnergyFunctional::builder(&mesh, &space, energy::presets::monostable())
            .build()
            .unwrap();
        let fields = CellFields::from_gradients(&f.cell_deformation_gradients(&u), &[(1.0, 1.0)]);
        let (_, single) =
            write_fields(&dir.join(sub), "one", &mesh, &space, &u, &fields, &[]).unwrap();
        assert!(check_xdmf(&single).is_empty(), "one state: no time series");
        write_fields_h5(&dir.join(sub), "fields", &mesh, &space, &u, &fields, &[]).unwrap();
        states.push(XdmfState {
            h5: format!("{sub}/fields.h5"),
            time: Some(k as f64 + 1.0),
            degree: Degree::P2,
            nodes: space.n_nodes(),
            cells: mesh.triangles.len(),
        });
    }
    let series = dir.join("fields.xdmf");
    write_xdmf(&series, &states).unwrap();
    let collections = check_xdmf(&series);
    assert_eq!(collections.len(), 2, "reference and deformed");
    for (name, times) in &collections {
        assert_eq!(times, &[1.0, 2.0], "{name}");
    }
    // A wrong size in a document is what the check finds.
    states[1].cells += 1;
    write_xdmf(&series, &states).unwrap();
    assert!(std::panic::catch_unwind(|| check_xdmf(&series)).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}
