//! Shared helpers for the golden replays in `tests/`.
