//! The energy density over numpy arrays, and its landscape report.

use nalgebra::Matrix2;
use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray3};
use pyo3::prelude::*;

use crate::convert::{by_name, from_json};
use crate::errors::{InputError, RunError};

/// W (n,) and P (n, 2, 2).
type EnergyAndStress<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, numpy::PyArray3<f64>>);

/// W and P = ∂W/∂F of a Table S1 preset at deformation gradients `f` ((n, 2, 2)): W as (n,)
/// and P as (n, 2, 2). W is +inf where det F ≤ 0.
#[pyfunction]
#[pyo3(signature = (f, preset = "bistable"))]
pub fn strain_energy<'py>(
    py: Python<'py>,
    f: PyReadonlyArray3<'py, f64>,
    preset: &str,
) -> PyResult<EnergyAndStress<'py>> {
    use energy::StrainEnergy;
    let density = by_name(&energy::Preset::ALL, energy::Preset::name, preset, "preset")?.density();
    let f = f.as_array();
    let shape = f.shape().to_vec();
    if shape[1..] != [2, 2] {
        return Err(InputError::new_err(format!(
            "f has shape {shape:?}: expected (n, 2, 2)"
        )));
    }
    let (mut w, mut p) = (
        Vec::with_capacity(shape[0]),
        Vec::with_capacity(4 * shape[0]),
    );
    for k in 0..shape[0] {
        let m = Matrix2::new(f[[k, 0, 0]], f[[k, 0, 1]], f[[k, 1, 0]], f[[k, 1, 1]]);
        let (wk, pk) = if m.determinant() > 0.0 {
            density.energy_and_stress(&m)
        } else {
            (f64::INFINITY, Matrix2::repeat(f64::NAN))
        };
        w.push(wk);
        p.extend([pk[(0, 0)], pk[(0, 1)], pk[(1, 0)], pk[(1, 1)]]);
    }
    let p = p.into_pyarray(py).reshape([shape[0], 2, 2])?;
    Ok((w.into_pyarray(py), p))
}

/// The energy landscape of a density, as `ecm-remodel energy --json` reports it: the
/// parameters, the wells and the rank-one connections between them, the uniaxial curve and
/// its stability, and, at `stretches` ((λ1, λ2) pairs), the Knowles–Sternberg ellipticity test.
#[pyfunction]
#[pyo3(signature = (preset = "bistable", fibre_law = "paper", stretches = None))]
pub fn landscape<'py>(
    py: Python<'py>,
    preset: &str,
    fibre_law: &str,
    stretches: Option<Vec<(f64, f64)>>,
) -> PyResult<Bound<'py, PyAny>> {
    let spec = energy::DensitySpec {
        preset: by_name(&energy::Preset::ALL, energy::Preset::name, preset, "preset")?,
        fibre_law: by_name(
            &energy::FibreLawKind::ALL,
            energy::FibreLawKind::name,
            fibre_law,
            "fibre_law",
        )?,
        a: None,
        penalty_a: None,
        penalty_b: None,
        no_penalty: false,
        average_points: 256,
    };
    let density = spec
        .build()
        .map_err(|e| InputError::new_err(e.to_string()))?;
    let report = energy::landscape(&density, stretches.as_deref())
        .map_err(|e| InputError::new_err(e.to_string()))?;
    let text = serde_json::to_string(&report).map_err(|e| RunError::new_err(e.to_string()))?;
    from_json(py, &text)
}
