//! `stick-tool`: work in progress.
