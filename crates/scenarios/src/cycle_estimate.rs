//! The discretisation error of an adaptive run, estimated from its own sequence of cycles: for
//! each quantity the change over the last cycle, continued as a geometric series at the rate
//! the last changes shrank. It holds for any scenario (no earlier measurement, no preset), but
//! only as far as the cycles converge steadily: it is not an a-posteriori bound.
//!
//! With values q₀ … q_k (cycle 0 the load steps' own mesh), Δ_m = |q_m − q_{m−1}| and the
//! rate r = (Δ_k / Δ_{k−m})^(1/m) over the last m = min(4, k − 1) cycles (the mean rate: one
//! cycle's change jumps where a measure moves to another cell, or the marker adds a layer),
//! the error of q_k is taken as Δ_k · r / (1 − r) where r < 1. Where r ≥ 1 (the changes do not
//! shrink) there is no estimate: Δ_k is reported as a lower bound. Relative errors are over
//! |q_k|. A quantity is within its target when its estimate is, or when its changes have
//! stopped shrinking at less than a tenth of the target (the noise of a measure taken at one
//! cell, such as the tether's narrowest section).

use serde::Serialize;

use crate::record::Quantities;

/// The targets the issue of a converged answer asks of the default run: energy, densified
/// area, tether width (relative).
pub const TARGETS: [f64; 3] = [1e-3, 0.05, 0.05];

/// The fewest cycles after cycle 0 before an estimate may end a run: two rates and a change.
pub const MIN_CYCLES: usize = 3;

/// One quantity's estimated error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QuantityEstimate {
    /// Estimated |q − q_∞| / |q| of the last cycle; with `bound` a lower bound only.
    pub relative: f64,
    /// The mean rate r the last changes shrank at (`None` with fewer than three values).
    pub rate: Option<f64>,
    /// True where the changes do not shrink (r ≥ 1): `relative` is the last change alone.
    pub bound: bool,
}

/// The estimate of a run's last cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CycleEstimate {
    pub energy: QuantityEstimate,
    pub densified_area: QuantityEstimate,
    /// `None` without a tether in the last two cycles.
    pub tether_width: Option<QuantityEstimate>,
    /// Every quantity within its target of [`TARGETS`] (a bound within a tenth of it), after
    /// at least [`MIN_CYCLES`] cycles, and the tether neither appeared nor went in the last.
    pub converged: bool,
    pub basis: &'static str,
}

/// The estimate of one sequence of values (the rule is in the module's doc); `None` with fewer
/// than two.
pub fn quantity_estimate(values: &[f64]) -> Option<QuantityEstimate> {
    let k = values.len().checked_sub(1).filter(|&k| k >= 1)?;
    let change = |m: usize| (values[m] - values[m - 1]).abs();
    let last = change(k);
    let scale = values[k].abs().max(f64::MIN_POSITIVE);
    let rate = (k >= 2).then(|| {
        let m = (k - 1).min(4);
        let before = change(k - m);
        if before > 0.0 {
            (last / before).powf(1.0 / m as f64)
        } else if last == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    });
    // A change of exactly zero (a measure that did not move in one cycle) says nothing of the
    // ones before it: the previous change is a bound instead.
    if last == 0.0 && k >= 2 && change(k - 1) > 0.0 {
        return Some(QuantityEstimate {
            relative: change(k - 1) / scale,
            rate,
            bound: true,
        });
    }
    Some(match rate {
        Some(r) if r < 1.0 => QuantityEstimate {
            relative: last * r / (1.0 - r) / scale,
            rate,
            bound: false,
        },
        _ => QuantityEstimate {
            relative: last / scale,
            rate,
            bound: true,
        },
    })
}

/// The estimate after the cycles whose quantities are `cycles` (cycle 0 first); `None` with
/// fewer than two.
pub fn cycle_estimate(cycles: &[Quantities]) -> Option<CycleEstimate> {
    let series = |f: fn(&Quantities) -> f64| cycles.iter().map(f).collect::<Vec<_>>();
    let energy = quantity_estimate(&series(|q| q.energy))?;
    let densified_area = quantity_estimate(&series(|q| q.densified_area))?;
    // The width is 0 in a cycle without a tether: only the run of cycles that have one.
    let widths = series(|q| q.tether_width);
    let with_tether = widths.iter().rev().take_while(|&&w| w > 0.0).count();
    let tether_width = (with_tether >= 2)
        .then(|| quantity_estimate(&widths[widths.len() - with_tether..]))
        .flatten();
    // A tether that appeared or went in the last cycle is the least converged state of all.
    let tether_changed = match widths[..] {
        [.., a, b] => (a > 0.0) != (b > 0.0),
        _ => false,
    };
    let within = |e: &QuantityEstimate, target: f64| {
        e.relative <= if e.bound { 0.1 * target } else { target }
    };
    let converged = cycles.len() > MIN_CYCLES
        && !tether_changed
        && within(&energy, TARGETS[0])
        && within(&densified_area, TARGETS[1])
        && tether_width.as_ref().is_none_or(|e| within(e, TARGETS[2]));
    Some(CycleEstimate {
        energy,
        densified_area,
        tether_width,
        converged,
        basis: "the adaptive cycles' last changes, continued geometrically at the rate they shrank",
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sequence converging geometrically: the estimate is its true remaining error.
    #[test]
    fn a_geometric_sequence_is_estimated_exactly() {
        let limit = 2.0;
        let values: Vec<f64> = (0..6).map(|k| limit + 0.3 * 0.6f64.powi(k)).collect();
        let e = quantity_estimate(&values).unwrap();
        let truth = (values[5] - limit).abs() / values[5];
        assert!(
            !e.bound && (e.relative / truth - 1.0).abs() < 1e-12,
            "{e:?} {truth}"
        );
        assert!((e.rate.unwrap() - 0.6).abs() < 1e-12);
    }

    /// The rate is the mean over the last four changes; changes that do not shrink give a
    /// bound.
    #[test]
    fn the_rate_is_the_mean_of_the_last_changes_and_growing_changes_are_a_bound() {
        // Changes 0.1, 0.05, 0.025, 0.005, 0.004: the rate over the last four is
        // (0.004 / 0.1)^(1/4).
        let values = [1.0, 1.1, 1.15, 1.175, 1.18, 1.184];
        let e = quantity_estimate(&values).unwrap();
        let r = 0.04f64.powf(0.25);
        assert!((e.rate.unwrap() - r).abs() < 1e-9, "{e:?}");
        assert!(
            (e.relative - 0.004 * r / (1.0 - r) / 1.184).abs() < 1e-9,
            "{e:?}"
        );
        // One change of exactly zero: the change before it, as a bound.
        let e = quantity_estimate(&[1.0, 1.1, 1.15, 1.15]).unwrap();
        assert!(e.bound && (e.relative - 0.05 / 1.15).abs() < 1e-12, "{e:?}");
        let growing = [1.0, 1.01, 1.03, 1.07];
        let e = quantity_estimate(&growing).unwrap();
        assert!(e.bound && (e.relative - 0.04 / 1.07).abs() < 1e-12, "{e:?}");
        assert_eq!(quantity_estimate(&[1.0]), None);
    }
}

#[cfg(test)]
mod cycle_tests {
    use super::*;

    fn cycle(energy: f64, tether_width: f64) -> Quantities {
        Quantities {
            energy,
            densified_area: 1.0,
            tether_width,
            centre_displacement: 0.0,
            max_density_ratio: 2.0,
            radial_bands: 0.0,
        }
    }

    /// Converging energies and a steady area converge, unless the tether just appeared.
    #[test]
    fn a_tether_that_appears_in_the_last_cycle_is_not_converged() {
        let energies = [1.0, 0.999, 0.9995, 0.99975, 0.999875];
        let steady: Vec<Quantities> = energies.iter().map(|&e| cycle(e, 0.4)).collect();
        assert!(cycle_estimate(&steady).unwrap().converged);
        let mut appeared: Vec<Quantities> = energies.iter().map(|&e| cycle(e, 0.0)).collect();
        appeared[4].tether_width = 0.4;
        let e = cycle_estimate(&appeared).unwrap();
        assert!(!e.converged && e.tether_width.is_none(), "{e:?}");
    }
}
