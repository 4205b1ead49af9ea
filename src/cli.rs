//! (placeholder: command line)
