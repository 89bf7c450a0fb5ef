//! `hysteresis-experiments`: work in progress.
