//! (placeholder: gp)
