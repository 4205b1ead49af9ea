//! (placeholder: syntax)
