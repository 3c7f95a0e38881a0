//! The paper's cases as data (tether pair, crack, multi-acini, ...), the quasi-static loading
//! path and the analysis of a solution. Nothing here is implemented yet (issue 5).
