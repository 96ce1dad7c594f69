//! Mission, fence and rally transfer (upload, download, clear, set current). Owned by the
//! mission-protocol work; see issue 2 §6.
