//! Link shapes for vision (being written).
