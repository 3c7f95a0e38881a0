//! Quadrature on the reference triangle {(ξ, η): ξ, η ≥ 0, ξ + η ≤ 1} (area 1/2) and on [0, 1].

/// Points and weights; weights sum to the measure of the domain.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule<const D: usize> {
    pub points: Vec<[f64; D]>,
    pub weights: Vec<f64>,
    /// Highest total degree integrated exactly.
    pub degree: usize,
}

pub type TriangleRule = Rule<2>;
pub type LineRule = Rule<1>;

/// Gauss–Legendre nodes and weights on [−1, 1] by Newton's method on Pₙ.
fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut t = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, t);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * t * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let (p, dp) = if n == 0 {
                (1.0, 0.0)
            } else if n == 1 {
                (t, 1.0)
            } else {
                (p1, n as f64 * (t * p1 - p0) / (t * t - 1.0))
            };
            let dt = p / dp;
            t -= dt;
            if dt.abs() < 1e-16 {
                let (mut q0, mut q1) = (1.0, t);
                for k in 2..=n {
                    let q2 = ((2 * k - 1) as f64 * t * q1 - (k - 1) as f64 * q0) / k as f64;
                    q0 = q1;
                    q1 = q2;
                }
                let dq = if n == 1 {
                    1.0
                } else {
                    n as f64 * (t * q1 - q0) / (t * t - 1.0)
                };
                w[i] = 2.0 / ((1.0 - t * t) * dq * dq);
                break;
            }
        }
        x[i] = t;
    }
    (x, w)
}

/// The n-point Gauss–Legendre rule on [0, 1], exact to degree 2n − 1.
pub fn line_rule(n: usize) -> LineRule {
    let (x, w) = gauss_legendre(n.max(1));
    Rule {
        points: x.iter().map(|&t| [0.5 * (t + 1.0)]).collect(),
        weights: w.iter().map(|&v| 0.5 * v).collect(),
        degree: 2 * n.max(1) - 1,
    }
}

fn symmetric(orbits: &[(f64, f64, f64)], degree: usize) -> TriangleRule {
    // Each orbit: (a, b, weight on the unit-area triangle) with points (a, b, 1 − a − b) permuted.
    let mut points = Vec::new();
    let mut weights = Vec::new();
    for &(a, b, w) in orbits {
        let c = 1.0 - a - b;
        let mut perms = vec![[a, b], [b, c], [c, a], [b, a], [c, b], [a, c]];
        perms.sort_by(|p, q| p[0].total_cmp(&q[0]).then(p[1].total_cmp(&q[1])));
        perms.dedup_by(|p, q| (p[0] - q[0]).abs() < 1e-15 && (p[1] - q[1]).abs() < 1e-15);
        for p in perms {
            points.push(p);
            weights.push(0.5 * w);
        }
    }
    Rule {
        points,
        weights,
        degree,
    }
}

/// A rule exact for polynomials of total degree ≤ `degree` (≥ 1): the centroid (1 point),
/// Strang–Fix 3 (degree 2), 6 (degree 4) and 7 (degree 5) point rules, and collapsed Gauss
/// product rules above. All weights positive, all points inside.
pub fn triangle_rule(degree: usize) -> TriangleRule {
    match degree {
        0 | 1 => symmetric(&[(1.0 / 3.0, 1.0 / 3.0, 1.0)], 1),
        2 => symmetric(&[(1.0 / 6.0, 1.0 / 6.0, 1.0 / 3.0)], 2),
        3 | 4 => symmetric(
            &[
                (
                    0.445_948_490_915_965,
                    0.445_948_490_915_965,
                    0.223_381_589_678_011,
                ),
                (
                    0.091_576_213_509_771,
                    0.091_576_213_509_771,
                    0.109_951_743_655_322,
                ),
            ],
            4,
        ),
        5 => symmetric(
            &[
                (1.0 / 3.0, 1.0 / 3.0, 0.225),
                (
                    0.470_142_064_105_115,
                    0.470_142_064_105_115,
                    0.132_394_152_788_506,
                ),
                (
                    0.101_286_507_323_456,
                    0.101_286_507_323_456,
                    0.125_939_180_544_827,
                ),
            ],
            5,
        ),
        p => {
            // ∫_T f = ∫₀¹∫₀¹ f(u, v(1 − u)) (1 − u) dv du: degree p + 1 in u, p in v.
            let nu = (p + 3) / 2;
            let nv = (p + 2) / 2;
            let (ru, rv) = (line_rule(nu), line_rule(nv));
            let mut points = Vec::new();
            let mut weights = Vec::new();
            for (pu, wu) in ru.points.iter().zip(&ru.weights) {
                for (pv, wv) in rv.points.iter().zip(&rv.weights) {
                    let u = pu[0];
                    points.push([u, pv[0] * (1.0 - u)]);
                    weights.push(wu * wv * (1.0 - u));
                }
            }
            Rule {
                points,
                weights,
                degree: p,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn factorial(n: usize) -> f64 {
        (1..=n).map(|k| k as f64).product()
    }

    #[test]
    fn triangle_rules_are_exact_up_to_their_degree() {
        for degree in 1..=10 {
            let r = triangle_rule(degree);
            assert!(r.degree >= degree);
            assert!(r.weights.iter().all(|&w| w > 0.0));
            assert!(
                r.points
                    .iter()
                    .all(|p| p[0] > 0.0 && p[1] > 0.0 && p[0] + p[1] < 1.0)
            );
            for a in 0..=degree {
                for b in 0..=degree - a {
                    let exact = factorial(a) * factorial(b) / factorial(a + b + 2);
                    let q: f64 = r
                        .points
                        .iter()
                        .zip(&r.weights)
                        .map(|(p, w)| w * p[0].powi(a as i32) * p[1].powi(b as i32))
                        .sum();
                    assert!(
                        (q - exact).abs() < 1e-14,
                        "degree {degree}: x^{a} y^{b}: {q} vs {exact}"
                    );
                }
            }
        }
        // And the next degree is not integrated exactly by the low-order tables (they are
        // really of the stated degree, not better by accident).
        for (degree, a) in [(1usize, 2i32), (2, 3), (4, 5), (5, 6)] {
            let r = triangle_rule(degree);
            let q: f64 = r
                .points
                .iter()
                .zip(&r.weights)
                .map(|(p, w)| w * p[0].powi(a))
                .sum();
            let exact = factorial(a as usize) * 1.0 / factorial(a as usize + 2);
            assert!(
                (q - exact).abs() > 1e-6,
                "degree {degree} is exact for x^{a}"
            );
        }
    }

    #[test]
    fn line_rules_are_exact_to_degree_2n_minus_1() {
        for n in 1..=8 {
            let r = line_rule(n);
            for k in 0..2 * n {
                let q: f64 = r
                    .points
                    .iter()
                    .zip(&r.weights)
                    .map(|(p, w)| w * p[0].powi(k as i32))
                    .sum();
                assert!((q - 1.0 / (k + 1) as f64).abs() < 1e-14, "n={n} k={k}");
            }
        }
    }
}
