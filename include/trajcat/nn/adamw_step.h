#pragma once
/// The trainers' optimizer step: gradient clipping to a global L2 norm, then AdamW, fused into
/// two passes over the parameters.
///
///   loss.backward();
///   const double grad_norm = nn::clip_and_step(optimizer, /*max_norm=*/1.0);
///
/// The same update as torch::nn::utils::clip_grad_norm_(parameters, max_norm) followed by
/// optimizer.step() (libtorch 1.13's AdamW: decoupled weight decay, bias-corrected moments, no
/// amsgrad), up to float rounding, with the optimizer's own state (exp_avg, exp_avg_sq, step),
/// so checkpoints and --resume are unchanged. libtorch runs that as about ten dispatched
/// operations per parameter tensor, each a pass over it (2,000 ops and 8.4 % of a small CAT
/// training step); here one pass sums the squared gradients and one updates every parameter,
/// moment and step, in parallel over fixed blocks of elements (the norm does not depend on
/// the thread count). Unlike clip_grad_norm_, the gradients are left as they were (unscaled).
///
/// Parameters that are not float32 contiguous CPU tensors (or an optimizer with amsgrad) take
/// libtorch's own path, as does everything with TRAJCAT_UNFUSED_ADAMW=1 (A/B and escape hatch).

namespace torch::optim {
class AdamW;
}

namespace trajcat::nn {

/// Clips the gradients of every parameter of `optimizer` (its parameter groups) to a total L2
/// norm of at most `max_norm` and takes one AdamW step with them. Returns the total norm
/// before clipping (NaN or infinite gradients give a non-finite norm and, as with libtorch,
/// non-finite parameters: the trainers stop on the next loss). Parameters without a gradient
/// are skipped.
double clip_and_step(torch::optim::AdamW& optimizer, double max_norm);

}  // namespace trajcat::nn
