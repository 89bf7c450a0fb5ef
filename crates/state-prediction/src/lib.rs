//! `state-prediction`: work in progress.
