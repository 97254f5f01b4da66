//! Sliding-mode rate controllers (placeholder, being written).
