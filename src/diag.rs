//! (placeholder: diagnostics)
