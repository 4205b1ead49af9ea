//! (placeholder: check)
