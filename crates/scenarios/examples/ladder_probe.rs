use scenarios::convergence::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let levels: usize = args.get(1).map(|a| a.parse().unwrap()).unwrap_or(4);
    let mut s =
        scenarios::preset(args.get(2).map(|s| s.as_str()).unwrap_or("smooth-pair")).unwrap();
    if let Some(o) = args.get(3) {
        s.discretisation.geometry_order = o.parse().unwrap();
    }
    if let Ok(m) = std::env::var("SCALE") {
        s.mesh.scale(m.parse().unwrap());
    }
    if let Ok(t) = std::env::var("TOL") {
        s.solver.gradient_tolerance = t.parse().unwrap();
    }
    for degree in [fem::Degree::P1, fem::Degree::P2] {
        let spec = LadderSpec {
            levels,
            degree,
            method: s.solver.method,
            start: LevelStart::Cold,
        };
        let l = run_ladder(&s, &spec, fem::Parallelism::Rayon, &mut |e| {
            if let LadderEvent::Solve(scenarios::Event::StepFinished { record, .. }) = &e {
                eprintln!(
                    "  step {} {} g {:.2e} it {}",
                    record.step, record.termination, record.grad_inf_norm, record.iterations
                );
            }
            if let LadderEvent::LevelFinished(l) = e {
                eprintln!(
                    "{:?} level {} cells {} dofs {} t {:.2}s evals {} E {:.15e} conv {}",
                    l.degree,
                    l.level,
                    l.cells,
                    l.dofs,
                    l.wall_time_s,
                    l.evaluations,
                    l.quantities.energy,
                    l.converged
                );
            }
        })
        .unwrap();
        for l in &l.levels {
            println!(
                "{:?} L{} errE {:.3e} l2 {:.3e} h1 {:.3e} dnext {:?} l2n {:?} h1n {:?}",
                l.degree,
                l.level,
                l.error_to_finest[0],
                l.l2_to_finest,
                l.h1_to_finest,
                l.difference_to_next.map(|d| d[0]),
                l.l2_to_next,
                l.h1_to_next
            );
        }
        for o in &l.orders {
            if ["energy", "l2", "h1"].contains(&o.quantity) {
                println!("{:?} orders {}: {:?}", degree, o.quantity, o.orders);
            }
        }
        for e in &l.extrapolations {
            if e.quantity == "energy" {
                println!("{e:?}");
            }
        }
    }
}
