//! One builder a section of the scene file: each reads its section, checks what the
//! constructors cannot know (which key and line a value came from), and builds through
//! the validating constructors of the particle API.

mod colliders;
mod emitters;
mod forces;
mod particles;

pub(in crate::scene) use colliders::{colliders, render};
pub(in crate::scene) use emitters::emitters;
pub(in crate::scene) use forces::{forces, procedural};
pub(in crate::scene) use particles::particles;

use super::{err, SceneError};
use crate::ParticleError;

/// A constructor's refusal at the key it came from.
fn at(text: &str, span: std::ops::Range<usize>, key: &str, e: ParticleError) -> SceneError {
    match e {
        ParticleError::Invalid { reason, .. } => err(text, span, key, reason),
        e => err(text, span, key, e.to_string()),
    }
}
