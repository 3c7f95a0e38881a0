//! Strain-energy densities W(F) of a 2×2 deformation gradient with first Piola stress and tangent.

use nalgebra::{Matrix2, Matrix4, Vector2};

use crate::error::{EnergyError, require};
use crate::fibre::FibreLaw;
use crate::invariant::{InvariantEnergy, VolumePenalty};
use crate::lanes::{LANES, Lanes, Real};

/// The tangent ∂P/∂F as a 4×4 matrix: entry (2i + j, 2k + l) is ∂P_ij/∂F_kl, i.e. F is
/// flattened row by row as (F11, F12, F21, F22).
pub type Tangent = Matrix4<f64>;

/// Index of F_ij in the row-major flattening used by [`Tangent`].
#[inline]
pub const fn flat(i: usize, j: usize) -> usize {
    2 * i + j
}

/// cof F = (det F) F⁻ᵀ = ∂(det F)/∂F.
#[inline]
pub fn cofactor(f: &Matrix2<f64>) -> Matrix2<f64> {
    Matrix2::new(f[(1, 1)], -f[(1, 0)], -f[(0, 1)], f[(0, 0)])
}

#[inline]
fn flatten(m: &Matrix2<f64>) -> nalgebra::Vector4<f64> {
    nalgebra::Vector4::new(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)])
}

/// A hyperelastic strain-energy density of the 2D deformation gradient F.
///
/// Where the density is +∞ (an inverted or crushed element behind a barrier) the energy is
/// `f64::INFINITY` and stress and tangent are NaN: callers must test the energy first.
pub trait StrainEnergy: Send + Sync {
    /// W(F).
    fn energy(&self, f: &Matrix2<f64>) -> f64;
    /// (W, P = ∂W/∂F).
    fn energy_and_stress(&self, f: &Matrix2<f64>) -> (f64, Matrix2<f64>);
    /// (W, P, ∂P/∂F).
    fn energy_stress_tangent(&self, f: &Matrix2<f64>) -> (f64, Matrix2<f64>, Tangent);

    /// (W, P) of [`LANES`] gradients at once, F and P as their entries in [`flat`] order, each
    /// a [`Lanes`] value: lane by lane the bits [`Self::energy_and_stress`] gives. The default
    /// calls it lane by lane; a density on the assembly's hot path overrides it with the same
    /// arithmetic over lanes, which the compiler vectorises.
    #[inline(always)]
    fn energy_and_stress_lanes(&self, f: &[Lanes; 4]) -> (Lanes, [Lanes; 4]) {
        let mut out = (Lanes::default(), [Lanes::default(); 4]);
        for l in 0..LANES {
            let (w, p) = self.energy_and_stress(&lane_matrix(f, l));
            out.0.0[l] = w;
            for (k, pk) in out.1.iter_mut().enumerate() {
                pk.0[l] = p[(k / 2, k % 2)];
            }
        }
        out
    }

    /// (W, P, ∂P/∂F) of [`LANES`] gradients at once, as [`Self::energy_and_stress_lanes`]; the
    /// tangent as its 16 entries, row-major in [`Tangent`]'s order.
    #[inline(always)]
    fn energy_stress_tangent_lanes(&self, f: &[Lanes; 4]) -> (Lanes, [Lanes; 4], [Lanes; 16]) {
        let mut out = (
            Lanes::default(),
            [Lanes::default(); 4],
            [Lanes::default(); 16],
        );
        for l in 0..LANES {
            let (w, p, t) = self.energy_stress_tangent(&lane_matrix(f, l));
            out.0.0[l] = w;
            for (k, pk) in out.1.iter_mut().enumerate() {
                pk.0[l] = p[(k / 2, k % 2)];
            }
            for (k, tk) in out.2.iter_mut().enumerate() {
                tk.0[l] = t[(k / 4, k % 4)];
            }
        }
        out
    }
}

/// Lane `l` of F given as its entries in [`flat`] order.
#[inline(always)]
fn lane_matrix(f: &[Lanes; 4], l: usize) -> Matrix2<f64> {
    Matrix2::new(f[0].0[l], f[1].0[l], f[2].0[l], f[3].0[l])
}

/// +∞ where `w` is not finite, as the scalar densities return behind a barrier.
#[inline(always)]
fn barrier_energy(w: Lanes) -> Lanes {
    w.map(|w| if w.is_finite() { w } else { f64::INFINITY })
}

/// NaN where `w` is not finite (stress and tangent behind a barrier), `v` elsewhere.
#[inline(always)]
fn behind_barrier(w: Lanes, v: Lanes) -> Lanes {
    w.zip_map(v, |w, v| if w.is_finite() { v } else { f64::NAN })
}

fn non_finite() -> (f64, Matrix2<f64>, Tangent) {
    (
        f64::INFINITY,
        Matrix2::from_element(f64::NAN),
        Tangent::from_element(f64::NAN),
    )
}

/// W(F) = f(I1(F), J(F)) for an isotropic density written in invariants.
///
/// P = 2 f_I F + f_J cof F and
/// ∂P/∂F = 2 f_I 𝕀 + 4 f_II F⊗F + 2 f_IJ (F⊗cof F + cof F⊗F) + f_JJ cof F⊗cof F + f_J ∂²J/∂F².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InvariantDensity<E>(pub E);

impl<E: InvariantEnergy> StrainEnergy for InvariantDensity<E> {
    #[inline]
    fn energy(&self, f: &Matrix2<f64>) -> f64 {
        self.0.value(f.norm_squared(), f.determinant())
    }

    #[inline]
    fn energy_and_stress(&self, f: &Matrix2<f64>) -> (f64, Matrix2<f64>) {
        let (w, w_i, w_j) = self.0.first(f.norm_squared(), f.determinant());
        if !w.is_finite() {
            return (f64::INFINITY, Matrix2::from_element(f64::NAN));
        }
        (w, f * (2.0 * w_i) + cofactor(f) * w_j)
    }

    #[inline]
    fn energy_stress_tangent(&self, f: &Matrix2<f64>) -> (f64, Matrix2<f64>, Tangent) {
        let d = self.0.second(f.norm_squared(), f.determinant());
        if !d.value.is_finite() {
            return non_finite();
        }
        let cof = cofactor(f);
        let p = f * (2.0 * d.d_i1) + cof * d.d_j;
        let fv = flatten(f);
        let cv = flatten(&cof);
        let mut t = fv * fv.transpose() * (4.0 * d.d_i1_i1)
            + (fv * cv.transpose() + cv * fv.transpose()) * (2.0 * d.d_i1_j)
            + cv * cv.transpose() * d.d_j_j;
        for k in 0..4 {
            t[(k, k)] += 2.0 * d.d_i1;
        }
        // ∂²J/∂F²: J = F11 F22 − F12 F21.
        t[(0, 3)] += d.d_j;
        t[(3, 0)] += d.d_j;
        t[(1, 2)] -= d.d_j;
        t[(2, 1)] -= d.d_j;
        (d.value, p, t)
    }

    // The lane versions repeat the arithmetic of the two above, operation for operation, in
    // the order nalgebra evaluates it (|F|² column by column, det F = F11 F22 − F21 F12,
    // outer products then the scalar factor): the tests compare them bit for bit.
    #[inline(always)]
    fn energy_and_stress_lanes(&self, f: &[Lanes; 4]) -> (Lanes, [Lanes; 4]) {
        let [f11, f12, f21, f22] = *f;
        let i1 = (f11 * f11 + f21 * f21) + (f12 * f12 + f22 * f22);
        let j = f11 * f22 - f21 * f12;
        let (w, w_i, w_j) = self.0.first_lanes(i1, j);
        let two_wi = Lanes::splat(2.0) * w_i;
        let cof = [f22, -f21, -f12, f11];
        let mut p = [Lanes::splat(0.0); 4];
        for (k, pk) in p.iter_mut().enumerate() {
            *pk = behind_barrier(w, f[k] * two_wi + cof[k] * w_j);
        }
        (barrier_energy(w), p)
    }

    #[inline(always)]
    fn energy_stress_tangent_lanes(&self, f: &[Lanes; 4]) -> (Lanes, [Lanes; 4], [Lanes; 16]) {
        let [f11, f12, f21, f22] = *f;
        let i1 = (f11 * f11 + f21 * f21) + (f12 * f12 + f22 * f22);
        let j = f11 * f22 - f21 * f12;
        let d = self.0.second_lanes(i1, j);
        let cof = [f22, -f21, -f12, f11];
        let two_wi = Lanes::splat(2.0) * d.d_i1;
        let mut p = [Lanes::splat(0.0); 4];
        for (k, pk) in p.iter_mut().enumerate() {
            *pk = behind_barrier(d.value, f[k] * two_wi + cof[k] * d.d_j);
        }
        let (s_ii, s_ij) = (Lanes::splat(4.0) * d.d_i1_i1, Lanes::splat(2.0) * d.d_i1_j);
        let mut t = [Lanes::splat(0.0); 16];
        for (k, tk) in t.iter_mut().enumerate() {
            let (a, b) = (k / 4, k % 4);
            *tk = f[a] * f[b] * s_ii
                + (f[a] * cof[b] + cof[a] * f[b]) * s_ij
                + cof[a] * cof[b] * d.d_j_j;
        }
        for k in 0..4 {
            t[5 * k] += two_wi;
        }
        t[3] += d.d_j;
        t[12] += d.d_j;
        t[6] -= d.d_j;
        t[9] -= d.d_j;
        for tk in &mut t {
            *tk = behind_barrier(d.value, *tk);
        }
        (barrier_energy(d.value), p, t)
    }
}

/// The orientation average Ŵ(F) = (1/π) ∫₀^π w(|F e(θ)|) dθ of any fibre law, by the periodic
/// trapezoidal rule on N directions θ_k = πk/N, plus an optional volume penalty Φ(det F).
///
/// The integrand is smooth and π-periodic when F is invertible, so the rule converges
/// spectrally (the error falls like exp(−c N λ1/λ2)). P and ∂P/∂F are the exact derivatives of the
/// discrete sum: with λ_k = |F e_k|, P = (1/N) Σ S(λ_k)/λ_k (F e_k ⊗ e_k). The rule is exactly
/// frame-indifferent, W(QF) = W(F); isotropy W(FQ) = W(F) holds to quadrature accuracy.
pub struct NumericalAverage<L> {
    law: L,
    directions: Vec<Vector2<f64>>,
    penalty: Option<VolumePenalty>,
}

/// The most directions a numerical average takes: the trapezoidal rule on a smooth periodic
/// integrand has converged to round-off long before this (256 is the default), and every
/// evaluation costs one law call per direction (docs/perf/from-source.md).
pub const MAX_AVERAGE_POINTS: usize = 10_000;

impl<L: FibreLaw> NumericalAverage<L> {
    /// `points` directions, an even number from 4 to [`MAX_AVERAGE_POINTS`], so that every
    /// other point is also a rule (used by [`Self::error_estimate`]).
    pub fn new(law: L, points: usize, penalty: Option<VolumePenalty>) -> Result<Self, EnergyError> {
        require(
            "averaging points",
            points as f64,
            (4..=MAX_AVERAGE_POINTS).contains(&points) && points % 2 == 0,
            "an even number from 4 to 10000",
        )?;
        let directions = (0..points)
            .map(|k| {
                let t = std::f64::consts::PI * k as f64 / points as f64;
                Vector2::new(t.cos(), t.sin())
            })
            .collect();
        Ok(Self {
            law,
            directions,
            penalty,
        })
    }

    pub fn points(&self) -> usize {
        self.directions.len()
    }

    pub fn law(&self) -> &L {
        &self.law
    }

    fn bulk_energy_with_stride(&self, f: &Matrix2<f64>, stride: usize) -> f64 {
        let mut sum = 0.0;
        let mut count = 0;
        for e in self.directions.iter().step_by(stride) {
            sum += self.law.energy((f * e).norm());
            count += 1;
        }
        sum / count as f64
    }

    /// |W_N − W_{N/2}|: the error of the rule with half the points, so a safe bound on the error
    /// of the full rule (which converges spectrally, hence much faster).
    pub fn error_estimate(&self, f: &Matrix2<f64>) -> f64 {
        (self.bulk_energy_with_stride(f, 1) - self.bulk_energy_with_stride(f, 2)).abs()
    }

    fn penalty_at(&self, j: f64) -> (f64, f64, f64) {
        self.penalty.map_or((0.0, 0.0, 0.0), |p| p.derivatives(j))
    }
}

impl<L: FibreLaw> StrainEnergy for NumericalAverage<L> {
    fn energy(&self, f: &Matrix2<f64>) -> f64 {
        self.bulk_energy_with_stride(f, 1) + self.penalty_at(f.determinant()).0
    }

    fn energy_and_stress(&self, f: &Matrix2<f64>) -> (f64, Matrix2<f64>) {
        let (w, p, _) = self.evaluate(f, false);
        (w, p)
    }

    fn energy_stress_tangent(&self, f: &Matrix2<f64>) -> (f64, Matrix2<f64>, Tangent) {
        self.evaluate(f, true)
    }
}

impl<L: FibreLaw> NumericalAverage<L> {
    fn evaluate(&self, f: &Matrix2<f64>, with_tangent: bool) -> (f64, Matrix2<f64>, Tangent) {
        let (phi, dphi, ddphi) = self.penalty_at(f.determinant());
        if !phi.is_finite() {
            return non_finite();
        }
        let inv_n = 1.0 / self.directions.len() as f64;
        let mut w = 0.0;
        let mut p = Matrix2::zeros();
        let mut t = Tangent::zeros();
        for e in &self.directions {
            let fe = f * e;
            let l = fe.norm();
            let s = self.law.force(l);
            w += self.law.energy(l);
            // d|Fe|/dF = (Fe ⊗ e)/λ.
            let dl = fe * e.transpose() / l;
            p += dl * s;
            if with_tangent {
                let dv = flatten(&dl);
                t += dv * dv.transpose() * (self.law.stiffness(l) - s / l);
                // (s/λ) δ_ik e_j e_l
                let c = s / l;
                for i in 0..2 {
                    for j in 0..2 {
                        for l2 in 0..2 {
                            t[(flat(i, j), flat(i, l2))] += c * e[j] * e[l2];
                        }
                    }
                }
            }
        }
        w *= inv_n;
        p *= inv_n;
        t *= inv_n;
        let cof = cofactor(f);
        p += cof * dphi;
        if with_tangent {
            let cv = flatten(&cof);
            t += cv * cv.transpose() * ddphi;
            t[(0, 3)] += dphi;
            t[(3, 0)] += dphi;
            t[(1, 2)] -= dphi;
            t[(2, 1)] -= dphi;
        }
        (w + phi, p, t)
    }
}

impl<S: StrainEnergy + ?Sized> StrainEnergy for Box<S> {
    fn energy(&self, f: &Matrix2<f64>) -> f64 {
        (**self).energy(f)
    }
    fn energy_and_stress(&self, f: &Matrix2<f64>) -> (f64, Matrix2<f64>) {
        (**self).energy_and_stress(f)
    }
    fn energy_stress_tangent(&self, f: &Matrix2<f64>) -> (f64, Matrix2<f64>, Tangent) {
        (**self).energy_stress_tangent(f)
    }
    fn energy_and_stress_lanes(&self, f: &[Lanes; 4]) -> (Lanes, [Lanes; 4]) {
        (**self).energy_and_stress_lanes(f)
    }
    fn energy_stress_tangent_lanes(&self, f: &[Lanes; 4]) -> (Lanes, [Lanes; 4], [Lanes; 16]) {
        (**self).energy_stress_tangent_lanes(f)
    }
}

/// W as a function of the principal stretches, W(λ1, λ2) = W(diag(λ1, λ2)).
pub fn principal_energy<S: StrainEnergy + ?Sized>(s: &S, l1: f64, l2: f64) -> f64 {
    s.energy(&Matrix2::new(l1, 0.0, 0.0, l2))
}
