//! Tests of the preconditioners: Jacobi, the Cholesky factor in each precision and ordering.

use faer::sparse::{SparseColMat, Triplet};

use super::factor::SingleFactor;
use super::ordering::nested_dissection;

#[cfg(unix)]
#[test]
fn metis_leaves_the_signal_handlers_as_they_were() {
    extern "C" fn handler(_: libc::c_int, _: *mut libc::siginfo_t, _: *mut libc::c_void) {}
    // SAFETY: a zeroed sigaction with a handler and flags set is a valid action; the
    // handler does nothing, and SIGTERM is not raised.
    unsafe {
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = handler as *const () as usize;
        action.sa_flags = libc::SA_SIGINFO | libc::SA_RESTART;
        assert_eq!(
            libc::sigaction(libc::SIGTERM, &action, std::ptr::null_mut()),
            0
        );
    }
    // A 30 × 30 five-point grid.
    let m = 30;
    let mut t = Vec::new();
    for j in 0..m * m {
        t.push(Triplet::new(j, j, 4.0));
        if j % m + 1 < m {
            t.push(Triplet::new(j + 1, j, -1.0));
        }
        if j + m < m * m {
            t.push(Triplet::new(j + m, j, -1.0));
        }
    }
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(m * m, m * m, &t).unwrap();
    assert!(nested_dissection(a.symbolic()).is_some());
    // SAFETY: reads the current action only, then puts the default back.
    let after = unsafe {
        let mut after: libc::sigaction = std::mem::zeroed();
        libc::sigaction(libc::SIGTERM, std::ptr::null(), &mut after);
        let mut default: libc::sigaction = std::mem::zeroed();
        default.sa_sigaction = libc::SIG_DFL;
        libc::sigaction(libc::SIGTERM, &default, std::ptr::null_mut());
        after
    };
    assert_eq!(after.sa_sigaction, handler as *const () as usize);
    // METIS puts handlers back with signal(), which drops SA_SIGINFO.
    assert_ne!(after.sa_flags & libc::SA_SIGINFO, 0);
}

#[test]
fn a_rounded_factor_holds_each_value_as_f32_in_half_the_slots() {
    for len in [0usize, 1, 2, 7, 1000] {
        let values: Vec<f64> = (0..len)
            .map(|i| (i as f64 * 0.37).sin() * 1e3 + 1e-9)
            .collect();
        let packed = SingleFactor::round(values.clone());
        assert_eq!(packed.words.len(), len.div_ceil(2));
        let got = packed.values();
        assert_eq!(got.len(), len);
        for (g, v) in got.iter().zip(&values) {
            assert_eq!(g.to_bits(), (*v as f32).to_bits());
        }
    }
}
