//! SVG drawings of the arm from FK (being written).
