//! The state of a solution at given points and along lines (the scenario's `probes`, and
//! `ecm-remodel probe` on a finished run's `fields.h5`): stretches, J, ρ/ρ0 and the direction of
//! largest stretch evaluated where asked, not averaged per cell, and the fibre orientation
//! density g(φ) there (Supplement eq. S2, Fig. 6).

use energy::{fibre_orientation_density, principal_stretches};
use fem::{Frame, Point, Sampler, Space};

use crate::error::ScenarioError;
use crate::scenario::ProbeLine;

/// The state of the matrix at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointState {
    pub reference: Point,
    pub deformed: Point,
    pub displacement: [f64; 2],
    pub det_f: f64,
    pub density_ratio: f64,
    /// Principal stretches, λ1 ≤ λ2.
    pub lambda1: f64,
    pub lambda2: f64,
    /// Unit direction of the largest stretch in the deformed configuration (eigenvector of
    /// FFᵀ for λ2²): the axis fibres align with.
    pub lambda2_direction: [f64; 2],
}

impl PointState {
    /// g at the spatial direction of angle `angle` (radians from the x axis): the density of
    /// fibre directions there, ∫₀^{2π} g = 1, uniform 1/2π where λ1 = λ2.
    pub fn orientation_density(&self, angle: f64) -> f64 {
        let axis = self.lambda2_direction[1].atan2(self.lambda2_direction[0]);
        fibre_orientation_density(self.lambda1, self.lambda2, angle - axis)
    }
}

/// The state at each of `points` (given in `frame`) of displacement `u` on `space`; `None`
/// where no cell holds the point.
pub fn probe(
    space: &Space,
    u: &[f64],
    frame: Frame,
    points: &[Point],
) -> Result<Vec<Option<PointState>>, ScenarioError> {
    let sampler = Sampler::new(space, u, frame).map_err(ScenarioError::Discretisation)?;
    Ok(probe_with(&sampler, points))
}

/// [`probe`] with a sampler already built (its point-location grid serves every call).
pub fn probe_with(sampler: &Sampler, points: &[Point]) -> Vec<Option<PointState>> {
    points
        .iter()
        .map(|&x| {
            sampler.sample(x).map(|s| {
                let p = principal_stretches(&s.gradient);
                let j = s.gradient.determinant();
                PointState {
                    reference: s.reference,
                    deformed: s.deformed,
                    displacement: s.displacement,
                    det_f: j,
                    density_ratio: 1.0 / j,
                    lambda1: p.lambda1,
                    lambda2: p.lambda2,
                    lambda2_direction: [p.spatial_dir2[0], p.spatial_dir2[1]],
                }
            })
        })
        .collect()
}

/// The sample points of `line` with their distance from its start.
pub fn line_points(line: &ProbeLine) -> Vec<(f64, Point)> {
    let n = line.samples.max(2);
    let d = [line.to[0] - line.from[0], line.to[1] - line.from[1]];
    let length = d[0].hypot(d[1]);
    (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            (
                t * length,
                [line.from[0] + t * d[0], line.from[1] + t * d[1]],
            )
        })
        .collect()
}
