//! URDF loading and its errors.
