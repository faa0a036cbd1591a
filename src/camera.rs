//! Camera model (placeholder, being written).
