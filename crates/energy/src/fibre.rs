//! Single-fibre laws: force S(λ) as a function of the effective stretch λ, energy
//! w(λ) = ∫₁^λ S (so w(1) = 0) and stiffness S'(λ).

use crate::error::{EnergyError, require};

/// A single-fibre constitutive law. All quantities are per fibre, dimensionless.
pub trait FibreLaw: Send + Sync {
    /// w(λ) = ∫₁^λ S(s) ds.
    fn energy(&self, stretch: f64) -> f64;
    /// S(λ) = w'(λ).
    fn force(&self, stretch: f64) -> f64;
    /// S'(λ) = w''(λ).
    fn stiffness(&self, stretch: f64) -> f64;
    /// The law as a polynomial in λ², when it is one: its orientation average then has an
    /// exact closed form in (I1, J) (see [`crate::ClosedFormAverage`]).
    fn even_polynomial(&self) -> Option<EvenPolynomial> {
        None
    }
}

/// Highest power n of λ^{2n} an [`EvenPolynomial`] holds.
pub const MAX_EVEN_DEGREE: usize = 4;

/// w(λ) = Σₙ cₙ λ^{2n}, n = 0..=[`MAX_EVEN_DEGREE`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvenPolynomial {
    /// cₙ, coefficient of λ^{2n}.
    pub coefficients: [f64; MAX_EVEN_DEGREE + 1],
}

impl FibreLaw for EvenPolynomial {
    fn energy(&self, stretch: f64) -> f64 {
        let s2 = stretch * stretch;
        self.coefficients
            .iter()
            .rev()
            .fold(0.0, |acc, &c| acc * s2 + c)
    }
    fn force(&self, stretch: f64) -> f64 {
        let s2 = stretch * stretch;
        let mut acc = 0.0;
        for n in (1..=MAX_EVEN_DEGREE).rev() {
            acc = acc * s2 + 2.0 * n as f64 * self.coefficients[n];
        }
        acc * stretch
    }
    fn stiffness(&self, stretch: f64) -> f64 {
        let s2 = stretch * stretch;
        let mut acc = 0.0;
        for n in (1..=MAX_EVEN_DEGREE).rev() {
            let m = 2.0 * n as f64;
            acc = acc * s2 + m * (m - 1.0) * self.coefficients[n];
        }
        acc
    }
    fn even_polynomial(&self) -> Option<EvenPolynomial> {
        Some(*self)
    }
}

/// The paper's law (Methods, eq. 5.1): S(λ) = λ⁵ − (a+1)λ³ + aλ, vanishing at 0, √a and 1;
/// w(λ) = λ⁶/6 − (a+1)λ⁴/4 + aλ²/2 + 1/12 − a/4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperLaw {
    a: f64,
    polynomial: EvenPolynomial,
}

impl PaperLaw {
    /// `a` (the paper's a_m) sets the relative height of the two fibre wells; 0 ≤ a < 1 so that
    /// the middle zero √a of S lies between 0 and 1.
    pub fn new(a: f64) -> Result<Self, EnergyError> {
        let a = require("a", a, (0.0..1.0).contains(&a), "0 <= a < 1")?;
        Ok(Self {
            a,
            polynomial: Self::polynomial(1.0, a),
        })
    }

    pub fn a(&self) -> f64 {
        self.a
    }

    /// k · (the paper's law with parameter a), as a polynomial in λ².
    fn polynomial(k: f64, a: f64) -> EvenPolynomial {
        EvenPolynomial {
            coefficients: [
                k * (1.0 / 12.0 - a / 4.0),
                k * a / 2.0,
                -k * (a + 1.0) / 4.0,
                k / 6.0,
                0.0,
            ],
        }
    }
}

/// Supplement: stable post-buckling, S(λ) = μ(λ³ − 1), w(λ) = μ(λ⁴/4 − λ + 3/4).
/// Not even in λ: its average needs [`crate::NumericalAverage`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubicLaw {
    mu: f64,
}

impl CubicLaw {
    pub fn new(mu: f64) -> Result<Self, EnergyError> {
        Ok(Self {
            mu: require("mu", mu, mu > 0.0, "mu > 0")?,
        })
    }
}

impl FibreLaw for CubicLaw {
    fn energy(&self, stretch: f64) -> f64 {
        self.mu * (stretch.powi(4) / 4.0 - stretch + 0.75)
    }
    fn force(&self, stretch: f64) -> f64 {
        self.mu * (stretch.powi(3) - 1.0)
    }
    fn stiffness(&self, stretch: f64) -> f64 {
        3.0 * self.mu * stretch * stretch
    }
}

/// Supplement: collapse, S(λ) = k(λ⁵ − λ), w(λ) = k(λ⁶/6 − λ²/2 + 1/3).
pub fn collapse_law(k: f64) -> Result<EvenPolynomial, EnergyError> {
    let k = require("k", k, k > 0.0, "k > 0")?;
    Ok(EvenPolynomial {
        coefficients: [k / 3.0, -k / 2.0, 0.0, k / 6.0, 0.0],
    })
}

/// Supplement: snap-through, S(λ) = k(λ⁵ − 3λ³/2 + λ/2), which is k times the paper's law
/// with a = 1/2.
pub fn snap_through_law(k: f64) -> Result<EvenPolynomial, EnergyError> {
    let k = require("k", k, k > 0.0, "k > 0")?;
    Ok(PaperLaw::polynomial(k, 0.5))
}

impl FibreLaw for PaperLaw {
    fn energy(&self, stretch: f64) -> f64 {
        self.polynomial.energy(stretch)
    }
    fn force(&self, stretch: f64) -> f64 {
        self.polynomial.force(stretch)
    }
    fn stiffness(&self, stretch: f64) -> f64 {
        self.polynomial.stiffness(stretch)
    }
    fn even_polynomial(&self) -> Option<EvenPolynomial> {
        Some(self.polynomial)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn laws() -> Vec<Box<dyn FibreLaw>> {
        vec![
            Box::new(PaperLaw::new(0.0).unwrap()),
            Box::new(PaperLaw::new(0.4696).unwrap()),
            Box::new(CubicLaw::new(1.3).unwrap()),
            Box::new(collapse_law(2.0).unwrap()),
            Box::new(snap_through_law(0.7).unwrap()),
        ]
    }

    #[test]
    fn every_law_is_unloaded_and_unstressed_at_unit_stretch() {
        for law in laws() {
            assert!(law.energy(1.0).abs() < 1e-15);
            assert!(law.force(1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn force_and_stiffness_are_derivatives_of_energy() {
        let h = 1e-6;
        for law in laws() {
            for &l in &[0.1, 0.45, 0.8, 1.0, 1.3] {
                let fd = (law.energy(l + h) - law.energy(l - h)) / (2.0 * h);
                assert!((fd - law.force(l)).abs() < 1e-8, "S at {l}");
                let fd = (law.force(l + h) - law.force(l - h)) / (2.0 * h);
                assert!((fd - law.stiffness(l)).abs() < 1e-7, "S' at {l}");
            }
        }
    }

    #[test]
    fn paper_law_force_matches_the_printed_polynomial() {
        let a = 0.4696;
        let law = PaperLaw::new(a).unwrap();
        for &l in &[0.2f64, 0.6, 1.1] {
            let printed = l.powi(5) - (a + 1.0) * l.powi(3) + a * l;
            assert!((law.force(l) - printed).abs() < 1e-14);
        }
        assert!(law.force(a.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn snap_through_and_collapse_match_their_printed_forces() {
        let s = snap_through_law(1.0).unwrap();
        let c = collapse_law(1.0).unwrap();
        for &l in &[0.3f64, 0.9, 1.2] {
            assert!((s.force(l) - (l.powi(5) - 1.5 * l.powi(3) + 0.5 * l)).abs() < 1e-14);
            assert!((c.force(l) - (l.powi(5) - l)).abs() < 1e-14);
        }
    }

    #[test]
    fn out_of_range_parameters_name_the_field() {
        let e = PaperLaw::new(1.0).unwrap_err();
        assert!(e.to_string().contains("a = 1"), "{e}");
        assert!(CubicLaw::new(0.0).unwrap_err().to_string().contains("mu"));
        assert!(collapse_law(f64::NAN).is_err());
    }
}
