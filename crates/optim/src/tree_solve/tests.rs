//! Tests of the tree solve: the split, and the same bits on any pool as faer's serial solve.

use super::*;
use faer::Side;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, Triplet};

#[test]
fn every_supernode_is_in_one_task_or_the_top_and_tasks_hold_whole_subtrees() {
    // Two unknowns per node of a 70 × 70 grid, each coupled to both of its own node's
    // and its eight neighbours' (dense enough for a supernodal factor, with a root
    // separator wider than a panel).
    let m = 70;
    let mut t = Vec::new();
    for i in 0..m {
        for j in 0..m {
            for (di, dj) in [(0isize, 0isize), (0, 1), (1, -1), (1, 0), (1, 1)] {
                let (ii, jj) = (i as isize + di, j as isize + dj);
                if ii >= m as isize || jj < 0 || jj >= m as isize {
                    continue;
                }
                let (a, b) = (i * m + j, ii as usize * m + jj as usize);
                for d in 0..2 {
                    for e in 0..2 {
                        if b > a || d >= e {
                            let v = if a == b && d == e { 20.0 } else { -1.0 };
                            t.push(Triplet::new(2 * b + d, 2 * a + e, v));
                        }
                    }
                }
            }
        }
    }
    let n = 2 * m * m;
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
    let symbolic = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams::default(),
    )
    .unwrap();
    let SymbolicCholeskyRaw::Supernodal(supernodal) = symbolic.raw() else {
        panic!("expected a supernodal factor");
    };
    let tree = TreeSolve::new(supernodal).expect("a postordered factor");
    let ns = supernodal.n_supernodes();
    let mut owner = vec![None; ns];
    for (k, task) in tree.tasks.iter().enumerate() {
        for (range, end_column) in task {
            assert_eq!(*end_column, tree.begin[range.end]);
            for s in range.clone() {
                assert!(owner[s].is_none(), "supernode {s} in two tasks");
                owner[s] = Some(k);
                // Whole subtrees: every row below s is in the range or in the top.
                for &r in &tree.rows[tree.row_ptr[s]..tree.row_ptr[s + 1]] {
                    let r = r as usize;
                    let in_range = r >= tree.begin[range.start] && r < *end_column;
                    assert!(in_range || tree.top_slot[r] != u32::MAX);
                }
            }
        }
    }
    for &s in &tree.top {
        assert!(owner[s].is_none(), "supernode {s} in a task and the top");
        owner[s] = Some(usize::MAX);
        // Above the top, only the top.
        for &r in &tree.rows[tree.row_ptr[s]..tree.row_ptr[s + 1]] {
            assert_ne!(tree.top_slot[r as usize], u32::MAX);
        }
    }
    assert!(owner.iter().all(Option::is_some));
    assert!(tree.tasks.len() >= 2 && !tree.top.is_empty());
    let widest = tree
        .top
        .iter()
        .map(|&s| tree.begin[s + 1] - tree.begin[s])
        .max();
    assert!(
        widest > Some(PANEL),
        "the panels of the top solve are not exercised"
    );
}
