//! Radial bands: runs and dips of the angular profile of J on a circle around a particle.

use fem::{CellLocator, Circle, Mesh};

use super::{
    BACKGROUND_QUANTILE, BAND_CIRCLE, BAND_HYSTERESIS, BAND_MIN_DEPTH, PROFILE_SAMPLES,
    PROFILE_WINDOW_DEG, on_circle,
};

/// Radial bands around each particle of `holes` in the cell field `det_f` on `mesh`.
///
/// The profile is J of the cell holding each of [`PROFILE_SAMPLES`] points on the circle
/// r = [`BAND_CIRCLE`] R (points outside the mesh are missing); the smoothed profile is its
/// circular moving average over [`PROFILE_WINDOW_DEG`] (missing points left out). With the
/// background b, the [`BACKGROUND_QUANTILE`] quantile of the smoothed profile, and its dip
/// Δ = b − min, a sample belongs to a band when it lies in either of two kinds of run:
///
/// * a *densified* run: the profile itself falls below `threshold` and the run lasts until it
///   rises above `threshold` + [`BAND_HYSTERESIS`] · max(b − `threshold`, 0);
/// * a *dip*: the smoothed profile falls below L = max(`threshold`, b − Δ / 2) and the run
///   lasts until it rises above E = L + [`BAND_HYSTERESIS`] · max(b − L, 0), less the samples
///   whose own J is above E; no dips when Δ < [`BAND_MIN_DEPTH`].
///
/// Missing points end every run. The count is the number of circular runs of band samples;
/// a circle that is all band is one (a ring). Densified runs keep the bands one cell wide that
/// the 2° average would wash out; dips catch diffuse bands (ε > 0) that never reach the
/// threshold, when they are at least half as deep as the deepest; the hysteresis keeps noise
/// and short shallow gaps from splitting a band, and a sample whose own J is above E splits a
/// dip even where the average bridges the gap.
pub fn radial_bands(mesh: &Mesh, holes: &[Circle], det_f: &[f64], threshold: f64) -> Vec<usize> {
    let locator = CellLocator::new(mesh);
    holes
        .iter()
        .map(|h| bands_on_circle(&locator, h, det_f, threshold))
        .collect()
}

/// The band count around one particle (the rule is on [`radial_bands`]).
pub(super) fn bands_on_circle(
    locator: &CellLocator,
    hole: &Circle,
    det_f: &[f64],
    threshold: f64,
) -> usize {
    bands_of_profile(
        &profile_around(locator, hole, det_f, BAND_CIRCLE),
        threshold,
    )
}

/// J of the cell holding each of the [`PROFILE_SAMPLES`] points on the circle r = `factor` R
/// around `hole`.
pub(super) fn profile_around(
    locator: &CellLocator,
    hole: &Circle,
    det_f: &[f64],
    factor: f64,
) -> Vec<Option<f64>> {
    (0..PROFILE_SAMPLES)
        .map(|k| on_circle(locator, hole, factor, k).map(|t| det_f[t]))
        .collect()
}

/// The band count of a circular profile sampled at equal angles (the rule is on
/// [`radial_bands`]).
pub(super) fn bands_of_profile(profile: &[Option<f64>], threshold: f64) -> usize {
    match band_runs(profile, threshold) {
        ProfileBands::Ring => 1,
        ProfileBands::Runs(runs) => runs.len(),
    }
}

/// The bands of a circular profile: the whole circle (a ring), or runs of samples.
pub(super) enum ProfileBands {
    Ring,
    /// Each run's samples in circular order, and the level J stays below along the band: the
    /// threshold for a run that reaches it, the dip level L otherwise.
    Runs(Vec<(Vec<usize>, f64)>),
}

/// The bands of a circular profile sampled at equal angles (the rule is on [`radial_bands`]).
pub(super) fn band_runs(profile: &[Option<f64>], threshold: f64) -> ProfileBands {
    let n = profile.len();
    let half = (0.5 * PROFILE_WINDOW_DEG / 360.0 * n as f64).round() as usize;
    let smoothed: Vec<Option<f64>> = (0..n)
        .map(|k| {
            let window = (n + k - half..=n + k + half).filter_map(|i| profile[i % n]);
            let (sum, count) = window.fold((0.0, 0usize), |(s, c), j| (s + j, c + 1));
            (count > 0).then(|| sum / count as f64)
        })
        .collect();
    let mut values: Vec<f64> = smoothed.iter().flatten().copied().collect();
    if values.is_empty() {
        return ProfileBands::Runs(Vec::new());
    }
    values.sort_by(f64::total_cmp);
    let background = values[(BACKGROUND_QUANTILE * (values.len() - 1) as f64) as usize];
    let dip = background - values[0];
    let exit_above = |level: f64| level + BAND_HYSTERESIS * (background - level).max(0.0);
    let mut band = runs_below(profile, threshold, exit_above(threshold));
    let dip_level = threshold.max(background - 0.5 * dip);
    if dip >= BAND_MIN_DEPTH {
        let exit = exit_above(dip_level);
        let dips = runs_below(&smoothed, dip_level, exit);
        // The average bridges a gap one cell wide between two bands; the gap's own J does not.
        for ((b, d), j) in band.iter_mut().zip(dips).zip(profile) {
            *b |= d && j.is_some_and(|j| j <= exit);
        }
    }
    let Some(start) = (0..n).find(|&k| !band[k]) else {
        return ProfileBands::Ring;
    };
    let mut runs: Vec<(Vec<usize>, f64)> = Vec::new();
    for step in 1..=n {
        let k = (start + step) % n;
        if !band[k] {
            continue;
        }
        if !band[(k + n - 1) % n] {
            runs.push((Vec::new(), dip_level));
        }
        let run = runs.last_mut().expect("a run starts at its first sample");
        run.0.push(k);
        if profile[k].is_some_and(|j| j < threshold) {
            run.1 = threshold;
        }
    }
    ProfileBands::Runs(runs)
}

/// Which samples of a circular profile lie in a run that starts below `enter` and lasts until
/// the profile rises above `exit` (≥ `enter`) or a sample is missing.
fn runs_below(profile: &[Option<f64>], enter: f64, exit: f64) -> Vec<bool> {
    let n = profile.len();
    let outside = |j: Option<f64>| j.is_none_or(|j| j > exit);
    // A walk must start outside every run; without such a sample the circle is one run or none.
    let Some(start) = (0..n).find(|&k| outside(profile[k])) else {
        let any = profile.iter().flatten().any(|&j| j < enter);
        return vec![any; n];
    };
    let mut inside = vec![false; n];
    let mut state = false;
    for step in 1..=n {
        let k = (start + step) % n;
        state = match profile[k] {
            None => false,
            Some(j) if state => j <= exit,
            Some(j) => j < enter,
        };
        inside[k] = state;
    }
    inside
}
