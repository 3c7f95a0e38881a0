//! The fill-reducing order of the unknowns: METIS's nested dissection renumbered in a
//! postorder of its elimination tree, or faer's minimum degree.

/// The order of the unknowns a factorisation is made in, chosen to keep the factor sparse.
/// Every apply reads the whole factor, so its size is an apply's cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FillOrdering {
    /// METIS's nested dissection (`METIS_NodeND`, default options), renumbered in a
    /// postorder: a smaller factor than [`Self::MinimumDegree`]'s on the project's meshes
    /// (docs/perf/from-source.md). Falls back to
    /// [`Self::MinimumDegree`] where METIS cannot be used (no off-diagonal entries, more than
    /// 2³⁰ of them, or a METIS error).
    ///
    /// While METIS runs (seconds on large meshes) it has its own
    /// handlers on SIGTERM and SIGABRT (GKlib's `gk_sigtrap`); the process's own are put back
    /// exactly afterwards. A SIGTERM inside that window is not seen by them.
    #[default]
    NestedDissection,
    /// faer's approximate minimum degree.
    MinimumDegree,
}

/// METIS's nested dissection of the graph of a symmetric matrix given by its lower triangle:
/// (forward, inverse), forward[new] = old. `None` where METIS cannot be used.
pub(super) fn nested_dissection(
    pattern: faer::sparse::SymbolicSparseColMatRef<'_, usize>,
) -> Option<(Vec<usize>, Vec<usize>)> {
    let n = pattern.nrows();
    let (col_ptr, row_idx) = (pattern.col_ptr(), pattern.row_idx());
    // The adjacency METIS reads: both triangles, no diagonal, in i32.
    let mut degree = vec![0usize; n];
    for j in 0..n {
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            if i > j {
                degree[i] += 1;
                degree[j] += 1;
            }
        }
    }
    let edges: usize = degree.iter().sum();
    if edges == 0 || edges > i32::MAX as usize || n > i32::MAX as usize {
        return None;
    }
    let mut xadj = Vec::with_capacity(n + 1);
    xadj.push(0i32);
    for &d in &degree {
        xadj.push(xadj.last().copied().unwrap_or(0) + d as i32);
    }
    let mut next: Vec<usize> = xadj[..n].iter().map(|&p| p as usize).collect();
    let mut adjncy = vec![0i32; edges];
    for j in 0..n {
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            if i > j {
                adjncy[next[i]] = j as i32;
                next[i] += 1;
                adjncy[next[j]] = i as i32;
                next[j] += 1;
            }
        }
    }
    drop(next);
    let mut options = [0 as metis_sys::idx_t; metis_sys::METIS_NOPTIONS as usize];
    let mut nvtxs = n as metis_sys::idx_t;
    let mut perm = vec![0 as metis_sys::idx_t; n];
    let mut iperm = vec![0 as metis_sys::idx_t; n];
    let status = {
        // METIS draws from the C library's global random number generator, seeded at each
        // call: two calls at once would interleave their draws and give orderings that
        // depend on timing. One call at a time keeps the ordering a function of the matrix.
        static METIS: std::sync::Mutex<()> = std::sync::Mutex::new(());
        let _one_at_a_time = METIS
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let handlers = SavedHandlers::save();
        // SAFETY: `options` has METIS_NOPTIONS entries; xadj has n + 1 entries,
        // nondecreasing from 0 to adjncy.len(); adjncy holds vertices in 0..n; perm and iperm
        // have n entries; no vertex weights (null, which METIS accepts). METIS only reads
        // xadj, adjncy and options and writes perm and iperm, all of which outlive the calls.
        let status = unsafe {
            metis_sys::METIS_SetDefaultOptions(options.as_mut_ptr());
            metis_sys::METIS_NodeND(
                &mut nvtxs,
                xadj.as_mut_ptr(),
                adjncy.as_mut_ptr(),
                std::ptr::null_mut(),
                options.as_mut_ptr(),
                perm.as_mut_ptr(),
                iperm.as_mut_ptr(),
            )
        };
        handlers.restore();
        status
    };
    drop((xadj, adjncy));
    if status != metis_sys::rstatus_et_METIS_OK {
        return None;
    }
    let forward: Vec<usize> = perm.iter().map(|&v| v as usize).collect();
    let inverse: Vec<usize> = iperm.iter().map(|&v| v as usize).collect();
    // A permutation, as faer requires (checked rather than trusted across the FFI).
    if !forward
        .iter()
        .enumerate()
        .all(|(new, &old)| old < n && inverse[old] == new)
    {
        return None;
    }
    Some(postordered(pattern, &forward, &inverse))
}

/// The process's actions for the two signals METIS's GKlib takes over during a call
/// (`gk_sigtrap`: SIGABRT and SIGTERM, through `signal`, which also drops the flags, such as
/// SA_SIGINFO, of the handlers it puts back).
struct SavedHandlers {
    #[cfg(unix)]
    actions: Vec<(libc::c_int, libc::sigaction)>,
}

impl SavedHandlers {
    fn save() -> Self {
        #[cfg(unix)]
        {
            let actions = [libc::SIGABRT, libc::SIGTERM]
                .into_iter()
                .filter_map(|signal| {
                    // SAFETY: a zeroed sigaction is a valid out-parameter; a null new action
                    // only reads the current one.
                    let mut action: libc::sigaction = unsafe { std::mem::zeroed() };
                    let ok = unsafe { libc::sigaction(signal, std::ptr::null(), &mut action) } == 0;
                    ok.then_some((signal, action))
                })
                .collect();
            Self { actions }
        }
        #[cfg(not(unix))]
        Self {}
    }

    fn restore(self) {
        #[cfg(unix)]
        for (signal, action) in &self.actions {
            // SAFETY: the action was read by sigaction for this signal, so it is valid for it.
            unsafe { libc::sigaction(*signal, action, std::ptr::null_mut()) };
        }
    }
}

/// The ordering (forward, inverse) renumbered in a postorder of its elimination tree: the
/// same fill, and every subtree's columns contiguous, as the tree solve needs (faer postorders
/// its own AMD ordering but takes a given one as it is).
fn postordered(
    pattern: faer::sparse::SymbolicSparseColMatRef<'_, usize>,
    forward: &[usize],
    inverse: &[usize],
) -> (Vec<usize>, Vec<usize>) {
    const NONE: usize = usize::MAX;
    let n = forward.len();
    let (col_ptr, row_idx) = (pattern.col_ptr(), pattern.row_idx());
    // Row k of the permuted lower triangle: the columns j < k it holds.
    let mut count = vec![0usize; n + 1];
    for j in 0..n {
        for &i in row_idx[col_ptr[j]..col_ptr[j + 1]]
            .iter()
            .filter(|&&i| i > j)
        {
            let (a, b) = (inverse[i], inverse[j]);
            count[a.max(b) + 1] += 1;
        }
    }
    for k in 0..n {
        count[k + 1] += count[k];
    }
    let mut next = count.clone();
    let mut columns = vec![0usize; count[n]];
    for j in 0..n {
        for &i in row_idx[col_ptr[j]..col_ptr[j + 1]]
            .iter()
            .filter(|&&i| i > j)
        {
            let (a, b) = (inverse[i], inverse[j]);
            columns[next[a.max(b)]] = a.min(b);
            next[a.max(b)] += 1;
        }
    }
    drop(next);
    // Liu's elimination tree, with path compression through `ancestor`.
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for k in 0..n {
        for &j in &columns[count[k]..count[k + 1]] {
            let mut r = j;
            while ancestor[r] != NONE && ancestor[r] != k {
                let up = ancestor[r];
                ancestor[r] = k;
                r = up;
            }
            if ancestor[r] == NONE {
                ancestor[r] = k;
                parent[r] = k;
            }
        }
    }
    drop(columns);
    drop(ancestor);
    // Children in increasing order, then a depth-first postorder from the roots.
    let mut first_child = vec![NONE; n];
    let mut next_sibling = vec![NONE; n];
    for k in (0..n).rev() {
        if parent[k] != NONE {
            next_sibling[k] = first_child[parent[k]];
            first_child[parent[k]] = k;
        }
    }
    let mut post_forward = Vec::with_capacity(n);
    let mut stack = Vec::new();
    for root in (0..n).filter(|&k| parent[k] == NONE) {
        stack.push(root);
        while let Some(&k) = stack.last() {
            let child = first_child[k];
            if child == NONE {
                stack.pop();
                post_forward.push(forward[k]);
            } else {
                // Visit the child next; the node is popped once it has no children left.
                first_child[k] = next_sibling[child];
                stack.push(child);
            }
        }
    }
    let mut post_inverse = vec![0usize; n];
    for (new, &old) in post_forward.iter().enumerate() {
        post_inverse[old] = new;
    }
    (post_forward, post_inverse)
}
