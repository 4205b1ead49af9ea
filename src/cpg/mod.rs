//! (placeholder: cpg)
