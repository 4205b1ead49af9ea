//! (placeholder: sim)
