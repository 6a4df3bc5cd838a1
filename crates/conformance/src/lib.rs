//! Cross-crate tests of riepbd, in an unpublished crate so that no published
//! crate has a dev-dependency on a crate that depends on it: the tests that
//! need several plugins at once live in `tests/`.
