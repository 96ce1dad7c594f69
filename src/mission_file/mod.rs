//! mission_file (under construction).
