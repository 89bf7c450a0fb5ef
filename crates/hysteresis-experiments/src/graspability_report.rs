//! Where the iCub left arm can grasp a stick (being written).
