//! Fuzz harnesses (work in progress).
