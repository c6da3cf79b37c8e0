//! Bags on DDS: the recorder's bag writer thread and the player of `uvss bag play`.

pub mod play;
pub mod writer;
