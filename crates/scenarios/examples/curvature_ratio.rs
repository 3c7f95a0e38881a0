//! Along the default method's run on the fixed-mesh tether pair, the curvature of each step
//! s = x_{k+1} − x_k in the Hessian against the rest stiffness K₀ (the preconditioner's
//! matrix): ρ_k = sᵀH(x_k)s / sᵀK₀s. Where ρ stays near 1, K₀ is as good as the Hessian and a
//! first-order method preconditioned by it loses little; where ρ ≪ 1 or ρ < 0 (a direction of
//! negative curvature) the descent is slow for a reason a second-order method can see.
//! Writes one CSV row per iteration (step, iteration, energy, max|∇Π|, ρ, sᵀHs, sᵀK₀s).
//!
//! ```sh
//! cargo run --release -p scenarios --example curvature_ratio -- OUT.csv [MESH_SCALE]
//! ```

use std::fmt::Write as _;
use std::ops::ControlFlow;

use optim::{
    IterationState, Minimizer, NonlinearCg, Objective, Observer, Stopping, SymmetricMatrix,
};
use scenarios::{FeObjective, functional, initial_guess, load_path, mesh, preconditioner, space};

/// Records ρ of every step from the iterate before it.
struct Curvature<'a, S: energy::StrainEnergy> {
    objective: FeObjective<'a, S>,
    rest: &'a SymmetricMatrix,
    previous: Vec<f64>,
    step: usize,
    rows: String,
    work: (Vec<f64>, Vec<f64>, Vec<f64>),
}

impl<S: energy::StrainEnergy> Observer for Curvature<'_, S> {
    fn observe(&mut self, _: &IterationState) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    fn observe_at(&mut self, state: &IterationState, x: &[f64]) -> ControlFlow<()> {
        let (s, hs, ks) = &mut self.work;
        for ((si, a), b) in s.iter_mut().zip(x).zip(&self.previous) {
            *si = a - b;
        }
        let h = self.objective.hessian(&self.previous).expect("a Hessian");
        h.apply(s, hs);
        self.rest.apply_to(s, ks);
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
        let (shs, sks) = (dot(s, hs), dot(s, ks));
        let _ = writeln!(
            self.rows,
            "{},{},{:.16e},{:.6e},{:.6e},{:.6e},{:.6e}",
            self.step,
            state.iteration,
            state.value,
            state.grad_inf_norm,
            shs / sks,
            shs,
            sks
        );
        self.previous.copy_from_slice(x);
        ControlFlow::Continue(())
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(out) = args.get(1) else {
        eprintln!("usage: curvature_ratio OUT.csv [MESH_SCALE]");
        std::process::exit(2)
    };
    let scale: f64 = args
        .get(2)
        .map_or(1.0, |a| a.parse().expect("a mesh scale"));
    let mut s = scenarios::tether_pair_fixed();
    s.mesh.scale(scale);
    let par = fem::Parallelism::Rayon;
    let mesh = mesh(&s).unwrap();
    let space = space(&s, &mesh);
    let path = load_path(&s);
    let mut f = functional(&s, &mesh, &space, fem::Load::contraction(path[0].clone())).unwrap();
    let m = preconditioner(&s, &space, &mut f, par).unwrap().unwrap();
    // K₀ itself, as the preconditioner factors it: no load, every displacement zero.
    let rest = {
        let at_rest = functional(&s, &mesh, &space, fem::Load::none(path[0].len())).unwrap();
        let zero = at_rest.unknowns(&vec![0.0; at_rest.dofs().free_index.len()]);
        SymmetricMatrix::from_lower(&at_rest.hessian_lower_matrix(&zero, par).unwrap())
    };
    let mut x = initial_guess(&s, &mesh, &space, &f, par, &mut |_| {})
        .unwrap()
        .x;
    let mut rows = String::from("step,iteration,energy,grad_inf_norm,ratio,sHs,sK0s\n");
    let stopping = Stopping {
        gradient_tolerance: s.solver.gradient_tolerance,
        max_iterations: s.solver.max_iterations,
        confirm_iterations: s.solver.confirm_iterations,
        ..Default::default()
    };
    for (k, contraction) in path.iter().enumerate() {
        f.set_load(&fem::Load::contraction(contraction.clone()))
            .unwrap();
        let n = x.len();
        let mut observer = Curvature {
            objective: FeObjective::new(&f, par),
            rest: &rest,
            previous: x.clone(),
            step: k + 1,
            rows: String::new(),
            work: (vec![0.0; n], vec![0.0; n], vec![0.0; n]),
        };
        let r = NonlinearCg::polak_ribiere_plus()
            .minimize(
                &FeObjective::new(&f, par),
                x,
                &stopping,
                Some(&m),
                &mut [&mut observer],
            )
            .unwrap();
        rows.push_str(&observer.rows);
        eprintln!(
            "step {}: {} iterations, {} evaluations, energy {:.10e}",
            k + 1,
            r.iterations,
            r.evaluations,
            r.value
        );
        x = r.x;
    }
    std::fs::write(out, rows).unwrap();
}
