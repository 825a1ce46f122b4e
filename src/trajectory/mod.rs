//! Exercises: the lab's file format (more to come).

pub mod lab;
