//! Where tool and robot meet: the nominal stick pose in the robot's root frame. The type lives
//! with the coupled model ([`tool_use::Placement`]); [`Placement::paper`] is the reproduction's
//! nominal pose (`docs/REPRODUCTION.md`).

pub use tool_use::Placement;
