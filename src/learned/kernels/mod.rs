//! The project's own training kernels for the flex backend (issue 33): convolution as im2col
//! and one matrix product per image, with its weight gradient the same way, and batch norm or
//! bias fused with the activation. `ops` makes them differentiable ops of burn's autodiff
//! backend; `conv` and `channel` are plain functions on f32 slices.

pub mod channel;
pub mod conv;

mod ops;

pub use channel::Activation;
pub use ops::{conv_norm_act, use_burns_own_ops};
