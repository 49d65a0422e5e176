//! The Sun direction (§1.4.1): the dissertation's equinox model and a dated almanac model.
