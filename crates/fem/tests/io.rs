//! HDF5/XDMF output read back, and the space it was written from rebuilt.

use fem::io::{CellFields, read_fields, write_fields};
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
        let (h5, xdmf) = write_fields(&dir, "fields", &mesh, &space, &u, &fields).unwrap();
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
