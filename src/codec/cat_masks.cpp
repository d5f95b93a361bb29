#include "trajcat/codec/cat_masks.h"

#include <ATen/ATen.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/shape.h"

namespace trajcat::codec {

at::Tensor encoder_attention_mask(int64_t num_latents, const at::Tensor& valid) {
  TRAJCAT_CHECK(num_latents >= 1, "encoder mask: K must be >= 1, got {}", num_latents);
  TRAJCAT_CHECK(valid.defined() && valid.dim() == 2 && valid.scalar_type() == at::kBool,
                "encoder mask: valid must be bool [B, N], got {}", nn::shape_of(valid));
  const int64_t B = valid.size(0);
  const int64_t L = num_latents + valid.size(1);
  at::Tensor keys = at::cat({at::ones({B, num_latents}, valid.options()), valid}, 1);  // [B, L]
  return keys.unsqueeze(1).expand({B, L, L});
}

at::Tensor decoder_attention_mask(int64_t num_latents, const at::Tensor& timestamps,
                                  DecoderMask mode) {
  TRAJCAT_CHECK(num_latents >= 1, "decoder mask: K must be >= 1, got {}", num_latents);
  TRAJCAT_CHECK(timestamps.defined() && timestamps.dim() == 2,
                "decoder mask: timestamps must be [B, N], got {}", nn::shape_of(timestamps));
  const int64_t B = timestamps.size(0);
  const int64_t K = num_latents;
  const int64_t N = timestamps.size(1);
  at::TensorOptions bools = timestamps.options().dtype(at::kBool);
  if (mode == DecoderMask::kFull) return at::ones({B, K + N, K + N}, bools);
  at::Tensor mask = at::zeros({B, K + N, K + N}, bools);
  mask.narrow(1, 0, K).narrow(2, 0, K).fill_(true);  // latents → latents
  mask.narrow(1, K, N).narrow(2, 0, K).fill_(true);  // queries → latents
  // queries → queries with s_j ≤ s_i
  mask.narrow(1, K, N).narrow(2, K, N).copy_(timestamps.unsqueeze(1) <= timestamps.unsqueeze(2));
  return mask;
}

at::Tensor decoder_step_mask(int64_t num_latents, int64_t n, DecoderMask mode,
                             const at::TensorOptions& options) {
  TRAJCAT_CHECK(num_latents >= 1 && n >= 1, "decoder mask: need K >= 1 and n >= 1, got {} and {}",
                num_latents, n);
  const int64_t K = num_latents;
  at::TensorOptions bools = options.dtype(at::kBool);
  if (mode == DecoderMask::kFull) return at::ones({1, K + n, K + n}, bools);
  at::Tensor mask = at::zeros({1, K + n, K + n}, bools);
  mask.narrow(2, 0, K).fill_(true);  // everyone → latents
  mask.narrow(1, K, n).narrow(2, K, n).copy_(at::ones({n, n}, bools).tril());  // queries ≤ i
  return mask;
}

}  // namespace trajcat::codec
