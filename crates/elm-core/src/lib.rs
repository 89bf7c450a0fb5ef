//! `elm-core`: work in progress.
