//! (placeholder: primitives)
