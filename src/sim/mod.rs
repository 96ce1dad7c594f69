//! The simulation world and its runtime.
