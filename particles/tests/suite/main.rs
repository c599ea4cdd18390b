//! The `particles` integration tests as one binary (one fat-LTO link instead of three).

mod closed_forms;
mod features;
mod forces_and_contacts;
mod scale;
mod scene_keys;
