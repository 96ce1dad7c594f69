//! smoothing (under construction).
