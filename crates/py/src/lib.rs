//! Python bindings (placeholder until the binding is written).
