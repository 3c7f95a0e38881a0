//! The hot path allocates nothing once warm: energy + gradient (with springs, free centres and
//! G_ε on P2) and the Cholesky preconditioner's apply, each on the calling thread and on the
//! rayon pool. Allocations are counted by this binary's global allocator, on every thread,
//! so this file holds one test: the harness must not run another beside it.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use energy::presets;
use fem::{
    BoundaryTag, Degree, DofMap, EnergyFunctional, Geometry, Load, MeshSizing, Parallelism,
    ParticleModel, ParticleSet, Space, mesh_geometry,
};
use optim::{FactorPrecision, Preconditioner, SparseCholeskyPreconditioner};

/// The system allocator, counting allocations and reallocations.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is passed to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` after `warm_up` calls of it.
fn allocations_of(warm_up: usize, mut f: impl FnMut()) -> usize {
    for _ in 0..warm_up {
        f();
    }
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 0..5 {
        f();
    }
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

/// Two contracting stiff particles with free centres in a held disk, P2 with G_ε: every term
/// a run can have.
fn functional() -> EnergyFunctional<energy::FibreDensity> {
    let g = Geometry::disk_with_pair(8.0, 3.0, [1.0, 1.2]);
    let mesh = mesh_geometry(&g, &MeshSizing::uniform(0.5)).unwrap();
    let space = Space::curved(&mesh, Degree::P2, &g);
    let mut dofs = DofMap::all_free(&space);
    dofs.fix_nodes(&space, &space.nodes_on(&mesh, BoundaryTag::Outer), |_| {
        [0.0, 0.0]
    });
    let particles = ParticleSet::on_holes(&g.holes, ParticleModel::StiffParticle, 10.0, true);
    EnergyFunctional::builder(&mesh, &space, presets::bistable())
        .dofs(dofs)
        .particles(particles, Load::contraction(vec![0.3, 0.2]))
        .higher_gradient(0.1, 24.0)
        .build()
        .unwrap()
}

#[test]
fn energy_gradient_and_preconditioner_apply_allocate_nothing_once_warm() {
    let f = functional();
    let n = f.dim();
    let x: Vec<f64> = (0..n).map(|i| 0.01 * (i as f64 * 0.7).sin()).collect();
    let mut g = vec![0.0; n];
    let a = f.hessian_lower_matrix(&x, Parallelism::Rayon).unwrap();
    let r: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut z = vec![0.0; n];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    // Every thread of the pool started (a starting thread allocates).
    pool.broadcast(|_| ());
    for parallelism in [Parallelism::Serial, Parallelism::Rayon] {
        let mut ws = f.workspace(parallelism);
        let count = pool.install(|| {
            allocations_of(2, || {
                std::hint::black_box(f.value_and_gradient(&x, &mut g, &mut ws));
            })
        });
        assert_eq!(count, 0, "energy + gradient, {parallelism:?}");
        for precision in [FactorPrecision::Double, FactorPrecision::Single] {
            let m = SparseCholeskyPreconditioner::from_lower_with(a.clone(), precision)
                .unwrap()
                .with_parallelism(parallelism);
            assert!(
                m.solve_split().is_some(),
                "the tree solve is what is counted"
            );
            let count = pool.install(|| allocations_of(2, || m.apply(&r, &mut z)));
            assert_eq!(count, 0, "apply, {precision:?}, {parallelism:?}");
        }
    }
    // The counter counts: a fresh vector is one allocation.
    assert!(allocations_of(0, || drop(std::hint::black_box(vec![0u8; 64]))) >= 5);
}
