//! (placeholder: report)
