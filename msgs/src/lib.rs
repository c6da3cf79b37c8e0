//! uvss message types.
