//! Whether the hot loops (fem's element loops, the preconditioner's triangular solves) run on
//! the rayon pool or on the calling thread only.

/// Where a loop runs. [`Parallelism::Serial`] is for callers that are themselves the parallel
/// work, such as the points of a parallel sweep. Either way the results have the same bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Parallelism {
    /// On the rayon pool the caller runs in (the global one unless installed otherwise).
    #[default]
    Rayon,
    Serial,
}
