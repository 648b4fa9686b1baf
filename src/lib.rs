//! quadsmc: top-level package.
