//! `icub-kinematics`: work in progress.
