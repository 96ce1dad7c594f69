//! guidance (under construction).
