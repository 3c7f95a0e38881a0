//! Helpers shared by the fem test files.

/// L v + Lᵀ v − diag(L) v for the lower triangle L of a symmetric matrix.
pub fn symmetric_product(lower: &faer::sparse::SparseColMat<usize, f64>, v: &[f64]) -> Vec<f64> {
    let l = lower.as_ref();
    let mut out = vec![0.0; v.len()];
    for j in 0..v.len() {
        let col = l.col_range(j);
        for (k, &i) in l.row_idx()[col.clone()].iter().enumerate() {
            assert!(i >= j, "entry ({i}, {j}) above the diagonal");
            let a = l.val()[col.start + k];
            out[i] += a * v[j];
            if i != j {
                out[j] += a * v[i];
            }
        }
    }
    out
}
