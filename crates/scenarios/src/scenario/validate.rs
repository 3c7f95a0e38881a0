//! Validation of a scenario: every field in range, with an error that names the field and
//! what is allowed, before anything is built from it.

use super::*;

fn range(field: &str, value: f64, ok: bool, allowed: &'static str) -> Result<(), ScenarioError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ScenarioError::OutOfRange {
            field: field.to_string(),
            value,
            allowed,
        })
    }
}

impl Scenario {
    /// Checks every field; the error names the field and its allowed range.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.validate_name()?;
        self.geometry.validate().map_err(ScenarioError::Geometry)?;
        self.validate_mesh_sizes()?;
        self.validate_discretisation()?;
        let p = self.material.parameters();
        energy::presets::fibre_density(&p).map_err(ScenarioError::Material)?;
        self.validate_particles()?;
        if let OuterBoundary::Sides(_) = self.outer_boundary {
            if !matches!(self.geometry.outer, fem::Outer::Rectangle { .. }) {
                return Err(ScenarioError::Invalid(
                    "outer_boundary: a condition per side needs geometry.outer of kind \"rectangle\"; a disk takes \"fixed\" or \"free\"".into(),
                ));
            }
        }
        range("epsilon", self.epsilon, self.epsilon >= 0.0, ">= 0")?;
        range("dg_alpha", self.dg_alpha, self.dg_alpha > 0.0, "> 0")?;
        if fem::check_higher_gradient(self.discretisation.degree, self.epsilon).is_err() {
            return Err(ScenarioError::Invalid(
                "epsilon > 0 needs discretisation.degree = \"p2\": P1 cannot carry the higher-gradient term".into(),
            ));
        }
        self.validate_loading()?;
        self.validate_probes()?;
        self.validate_solver()?;
        Ok(())
    }

    fn validate_probes(&self) -> Result<(), ScenarioError> {
        let p = &self.probes;
        if p.lines.len() > MAX_PROBE_LINES || p.points.len() > MAX_PROBE_POINTS {
            return Err(ScenarioError::Invalid(format!(
                "probes: {} lines and {} points; allowed at most {MAX_PROBE_LINES} lines and {MAX_PROBE_POINTS} points",
                p.lines.len(),
                p.points.len()
            )));
        }
        let finite = |field: String, x: [f64; 2]| {
            if x[0].is_finite() && x[1].is_finite() {
                Ok(())
            } else {
                Err(ScenarioError::Invalid(format!(
                    "{field} = [{}, {}] is out of range: allowed finite coordinates",
                    energy::number(x[0]),
                    energy::number(x[1])
                )))
            }
        };
        for (i, l) in p.lines.iter().enumerate() {
            finite(format!("probes.lines[{i}].from"), l.from)?;
            finite(format!("probes.lines[{i}].to"), l.to)?;
            if l.from == l.to {
                return Err(ScenarioError::Invalid(format!(
                    "probes.lines[{i}]: from and to are the same point; a line needs two"
                )));
            }
            let n = l.samples as f64;
            range(
                &format!("probes.lines[{i}].samples"),
                n,
                (2.0..=MAX_LINE_SAMPLES as f64).contains(&n),
                "2 to 100000",
            )?;
        }
        for (i, &x) in p.points.iter().enumerate() {
            finite(format!("probes.points[{i}]"), x)?;
        }
        Ok(())
    }

    /// Expanding particles (u0 < 0) grow towards each other, the cuts and the outer boundary: at
    /// full expansion each gap must still hold one mesh size (half of one to a cut), or the
    /// starting field inverts cells.
    fn check_expansion_clearances(&self) -> Result<(), ScenarioError> {
        let holes = &self.geometry.holes;
        let growth = |i: usize| (-self.particles.contraction[i]).max(0.0);
        let too_close = |what: String, gap: f64, grown: f64, h: f64| {
            Err(ScenarioError::Invalid(format!(
                "{what} {gap:.4} apart, and expand by {grown:.4} in all at full load: less than {} would remain; expand less, move them apart or refine the mesh there",
                energy::number(h)
            )))
        };
        for i in 0..holes.len() {
            for j in 0..i {
                let grown = growth(i) + growth(j);
                if grown == 0.0 {
                    continue;
                }
                let (a, b) = (holes[j], holes[i]);
                let d = (a.centre[0] - b.centre[0]).hypot(a.centre[1] - b.centre[1]);
                let gap = d - a.radius - b.radius;
                let mid = [
                    0.5 * (a.centre[0] + b.centre[0]),
                    0.5 * (a.centre[1] + b.centre[1]),
                ];
                let h = self.mesh.size_at(&self.geometry, mid);
                if gap - grown < h {
                    return too_close(format!("particles {j} and {i} are"), gap, grown, h);
                }
            }
            let grown = growth(i);
            for (k, cut) in self.geometry.cuts.iter().enumerate() {
                if grown == 0.0 {
                    break;
                }
                let gap = fem::segment_distance(holes[i].centre, cut.a, cut.b) - holes[i].radius;
                let h = self
                    .mesh
                    .size_at(&self.geometry, cut.a)
                    .min(self.mesh.size_at(&self.geometry, cut.b));
                if gap - grown < 0.5 * h {
                    return too_close(format!("particle {i} and cut {k} are"), gap, grown, 0.5 * h);
                }
            }
            if grown > 0.0 {
                let gap = self.geometry.outer.clearance(holes[i].centre) - holes[i].radius;
                let h = self
                    .mesh
                    .size_at(&self.geometry, holes[i].centre)
                    .min(self.mesh.h);
                if gap - grown < h {
                    return too_close(
                        format!("particle {i} and the outer boundary are"),
                        gap,
                        grown,
                        h,
                    );
                }
            }
        }
        Ok(())
    }

    /// Checks the mesh sizes alone (callers that scale them check the sizes as written first).
    pub fn validate_mesh_sizes(&self) -> Result<(), ScenarioError> {
        range("mesh.h", self.mesh.h, self.mesh.h > 0.0, "> 0")?;
        self.mesh
            .validate(&self.geometry)
            .map_err(ScenarioError::Geometry)
    }

    /// The name, which is the default output directory out/<name>.
    fn validate_name(&self) -> Result<(), ScenarioError> {
        if self.name.trim().is_empty() {
            return Err(ScenarioError::Invalid("name must not be empty".into()));
        }
        // The name is the default output directory, out/<name>: a plain file name only.
        let plain = self.name.len() <= 100
            && !self.name.starts_with('.')
            && self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
        if !plain {
            return Err(ScenarioError::Invalid(format!(
                "name = {:?} is not allowed: it names the output directory out/<name>, so use up to 100 letters, digits, '-', '_' and '.', not starting with '.'",
                self.name.chars().take(100).collect::<String>()
            )));
        }
        Ok(())
    }

    /// `[discretisation]`: quadrature, geometry order and the adaptive cycles.
    fn validate_discretisation(&self) -> Result<(), ScenarioError> {
        let q = self.discretisation.quadrature_degree as f64;
        range(
            "discretisation.quadrature_degree",
            q,
            (1.0..=10.0).contains(&q),
            "1 to 10",
        )?;
        let o = self.discretisation.geometry_order as f64;
        range(
            "discretisation.geometry_order",
            o,
            o == 1.0 || o == 2.0,
            "1 (straight cells) or 2 (curved P2 cells along circles)",
        )?;
        let c = self.discretisation.adaptive_cycles as f64;
        range(
            "discretisation.adaptive_cycles",
            c,
            c <= MAX_ADAPTIVE_CYCLES as f64,
            "0 to 30",
        )?;
        let f = self.discretisation.marking_fraction;
        range(
            "discretisation.marking_fraction",
            f,
            f > 0.0 && f <= 1.0,
            "(0, 1]",
        )?;
        let b = self.discretisation.band_cell_size;
        range(
            "discretisation.band_cell_size",
            b,
            b.is_finite() && b >= 0.0,
            "0 (the gradient-jump marker) or a length > 0",
        )?;
        let b = self.discretisation.band_buffer;
        range(
            "discretisation.band_buffer",
            b,
            b.is_finite() && b >= 0.0,
            "0 (a quarter of the smallest radius) or a length > 0",
        )?;
        let m = self.discretisation.adaptive_max_cells as f64;
        range(
            "discretisation.adaptive_max_cells",
            m,
            (100.0..=5e7).contains(&m),
            "100 to 50000000",
        )?;
        if self.discretisation.adaptive_cycles > 0 && self.loading.reverse {
            return Err(ScenarioError::Invalid(
                "discretisation.adaptive_cycles > 0 needs loading.reverse = false: the cycles refine the final state"
                    .into(),
            ));
        }
        Ok(())
    }

    /// `[particles]` against the holes: one contraction each, in range, and room to expand; the spring and the model.
    fn validate_particles(&self) -> Result<(), ScenarioError> {
        let n = self.geometry.holes.len();
        if n == 0 {
            return Err(ScenarioError::Invalid(
                "geometry.holes: at least one particle is needed".into(),
            ));
        }
        if self.particles.contraction_percent.is_some() {
            return Err(ScenarioError::Invalid(
                "particles.contraction_percent is read from scenario files only: set particles.contraction (u0) in code".into(),
            ));
        }
        if self.particles.contraction.len() != n {
            return Err(ScenarioError::Invalid(format!(
                "particles.contraction has {} values for {n} holes: give one per hole",
                self.particles.contraction.len()
            )));
        }
        for (i, (&u0, h)) in self
            .particles
            .contraction
            .iter()
            .zip(&self.geometry.holes)
            .enumerate()
        {
            if !(u0.is_finite() && u0 < h.radius && u0 > -h.radius) {
                // Say the radius and the unit: u0 is a length, where the command line's
                // --contraction is a percent.
                return Err(ScenarioError::Invalid(format!(
                    "particles.contraction[{i}] = {} is out of range: allowed -R < u0 < R with R = {} (hole {i}'s radius); u0 is a length in the geometry's units (particles.contraction_percent takes % of R instead)",
                    energy::number(u0),
                    energy::number(h.radius)
                )));
            }
        }
        self.check_expansion_clearances()?;
        // The paper uses k = 1 to 100; far stiffer springs only make the Hessian singular
        // to round-off (the preconditioner's factorisation fails).
        range(
            "particles.k",
            self.particles.k,
            self.particles.k > 0.0 && self.particles.k <= 1e6,
            "0 < k <= 1e6",
        )?;
        if self.particles.model == ParticleModel::Prescribed && self.particles.free_centres {
            return Err(ScenarioError::Invalid(
                "particles.free_centres: a prescribed displacement fixes the centres; set it to false".into(),
            ));
        }
        Ok(())
    }

    /// `[loading]`: the steps and a partial return.
    fn validate_loading(&self) -> Result<(), ScenarioError> {
        let n = self.geometry.holes.len();
        let steps = self.loading.steps as f64;
        range(
            "loading.steps",
            steps,
            (1.0..=1000.0).contains(&steps),
            "1 to 1000",
        )?;
        if let Some(back) = self.loading.reverse_steps {
            if !self.loading.reverse {
                return Err(ScenarioError::Invalid(
                    "loading.reverse_steps needs loading.reverse = true: it is the reverse leg's number of steps".into(),
                ));
            }
            let back = back as f64;
            range(
                "loading.reverse_steps",
                back,
                (1.0..=1000.0).contains(&back),
                "1 to 1000",
            )?;
        }
        if let Some(r) = &self.loading.reverse_to {
            if !self.loading.reverse {
                return Err(ScenarioError::Invalid(
                    "loading.reverse_to needs loading.reverse = true: it is where the reverse leg ends".into(),
                ));
            }
            if r.len() != n {
                return Err(ScenarioError::Invalid(format!(
                    "loading.reverse_to has {} values for {n} holes: give one per hole",
                    r.len()
                )));
            }
            for (i, (&v, &u0)) in r.iter().zip(&self.particles.contraction).enumerate() {
                if !(v.is_finite() && v >= u0.min(0.0) && v <= u0.max(0.0)) {
                    return Err(ScenarioError::Invalid(format!(
                        "loading.reverse_to[{i}] = {} is out of range: allowed between 0 and particles.contraction[{i}] = {} (a partial return)",
                        energy::number(v),
                        energy::number(u0)
                    )));
                }
            }
        }
        Ok(())
    }

    /// `[solver]`: the tolerance and the plateau check.
    fn validate_solver(&self) -> Result<(), ScenarioError> {
        let t = self.solver.gradient_tolerance;
        // Below 1e-14 a max-norm of a gradient sits in round-off: the line search fails.
        range("solver.gradient_tolerance", t, t >= 1e-14, ">= 1e-14")?;
        let c = self.solver.confirm_iterations as f64;
        range(
            "solver.confirm_iterations",
            c,
            c <= 100_000.0,
            "0 to 100000",
        )?;
        Ok(())
    }
}
