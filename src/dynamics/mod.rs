//! dynamics (under construction).
