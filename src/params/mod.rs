//! params (under construction).
