//! SQuadGen networks (placeholder until the nets issue lands).
