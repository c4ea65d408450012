//! placeholder, replaced by the bindings
