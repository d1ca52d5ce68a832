//! sqp (in progress).
