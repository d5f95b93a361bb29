#include "nn/onednn_gemm.h"

#include <vector>

#include <ATen/ATen.h>
#include <torch/autograd.h>

#include "nn/kernel_switch.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/shape.h"

#ifdef TRAJCAT_WITH_ONEDNN
#include <oneapi/dnnl/dnnl.h>
#endif

namespace trajcat::nn {
namespace {

#ifdef TRAJCAT_WITH_ONEDNN
bool cpu_float(const at::Tensor& t) {
  return t.defined() && t.is_cpu() && t.scalar_type() == at::kFloat && !t.is_sparse();
}
#endif

/// c [m, n] = beta · c + op(a) · op(b) (row-major; op transposes where asked), every operand
/// contiguous as stored (a [m, k] or [k, m], b [k, n] or [n, k]). Reached only where
/// onednn_gemm_applies, which is false in a build without oneDNN.
void gemm_into(at::Tensor& c, const at::Tensor& a, bool trans_a, const at::Tensor& b, bool trans_b,
               float beta) {
  const int64_t m = c.size(0), n = c.size(1), k = trans_a ? a.size(0) : a.size(1);
#ifdef TRAJCAT_WITH_ONEDNN
  const int64_t lda = trans_a ? m : k, ldb = trans_b ? k : n;
  const dnnl_status_t status =
      dnnl_sgemm(trans_a ? 'T' : 'N', trans_b ? 'T' : 'N', m, n, k, 1.0f, a.data_ptr<float>(), lda,
                 b.data_ptr<float>(), ldb, beta, c.data_ptr<float>(), n);
  TRAJCAT_CHECK(status == dnnl_success, "oneDNN sgemm [{} x {}] · [{} x {}] failed with status {}",
                m, k, k, n, static_cast<int>(status));
#else
  (void)b, (void)trans_b, (void)beta;
  fail("oneDNN linear: trajcat was built without oneDNN ([{} x {}] · [{} x {}])", m, k, k, n);
#endif
}

/// x [rows, in] · wᵀ [in, out] + bias, all contiguous; not differentiable.
at::Tensor forward_product(const at::Tensor& x, const at::Tensor& w, const at::Tensor& bias) {
  at::Tensor y = at::empty({x.size(0), w.size(0)}, x.options());
  // Not bias.expand(...).contiguous(): with one row that is the bias itself, which beta = 1
  // would then overwrite.
  if (bias.defined()) y.copy_(bias.expand(y.sizes()));
  gemm_into(y, x, false, w, true, bias.defined() ? 1.0f : 0.0f);
  return y;
}

/// grad_y [rows, out] · w [out, in] → grad_x [rows, in].
at::Tensor input_gradient(const at::Tensor& grad_y, const at::Tensor& w) {
  at::Tensor grad_x = at::empty({grad_y.size(0), w.size(1)}, grad_y.options());
  gemm_into(grad_x, grad_y, false, w, false, 0.0f);
  return grad_x;
}

/// grad_yᵀ [out, rows] · x [rows, in] → grad_w [out, in].
at::Tensor weight_gradient(const at::Tensor& grad_y, const at::Tensor& x) {
  at::Tensor grad_w = at::empty({grad_y.size(1), x.size(1)}, x.options());
  gemm_into(grad_w, grad_y, true, x, false, 0.0f);
  return grad_w;
}

/// The autograd function over 2-D, contiguous operands. libtorch 1.13's Function::apply does
/// not take undefined tensors, so "no bias" is an empty tensor here.
struct LinearFunction : public torch::autograd::Function<LinearFunction> {
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& x,
                            const at::Tensor& w, const at::Tensor& bias_or_empty) {
    ctx->save_for_backward({x, w});
    const bool has_bias = bias_or_empty.numel() > 0;
    ctx->saved_data["has_bias"] = has_bias;
    return forward_product(x, w, has_bias ? bias_or_empty : at::Tensor());
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const at::Tensor& x = saved[0];
    const at::Tensor& w = saved[1];
    const at::Tensor grad_y = grads[0].contiguous();
    const bool has_bias = ctx->saved_data["has_bias"].toBool();
    at::Tensor grad_x, grad_w, grad_b;
    if (at::GradMode::is_enabled()) {  // building a graph of the backward: libtorch's ops
      if (ctx->needs_input_grad(0)) grad_x = at::mm(grad_y, w);
      if (ctx->needs_input_grad(1)) grad_w = at::mm(grad_y.t(), x);
    } else {
      if (ctx->needs_input_grad(0)) grad_x = input_gradient(grad_y, w);
      if (ctx->needs_input_grad(1)) grad_w = weight_gradient(grad_y, x);
    }
    if (has_bias && ctx->needs_input_grad(2)) grad_b = grad_y.sum(0);
    return {grad_x, grad_w, grad_b};
  }
};

}  // namespace

bool onednn_gemm_applies(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias) {
#ifdef TRAJCAT_WITH_ONEDNN
  static const bool enabled = !switched_off("TRAJCAT_BLAS_LINEAR");
  if (!enabled || !cpu_float(x) || !cpu_float(weight) || weight.dim() != 2 || x.dim() < 1) {
    return false;
  }
  const int64_t in = weight.size(1);
  if (in < 1 || weight.size(0) < 1 || x.size(-1) != in || x.numel() == 0) return false;
  return !bias.defined() || (cpu_float(bias) && bias.dim() == 1 && bias.size(0) == weight.size(0));
#else
  (void)x, (void)weight, (void)bias;
  return false;
#endif
}

at::Tensor onednn_linear(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias) {
  TRAJCAT_CHECK(onednn_gemm_applies(x, weight, bias),
                "oneDNN linear: expected float32 CPU x [..., in], weight [out, in] and bias "
                "[out], got {}, {} and {}",
                shape_of(x), shape_of(weight), shape_of(bias));
  const int64_t in = weight.size(1);
  const at::Tensor rows = x.reshape({-1, in}).contiguous();
  const at::Tensor w = weight.contiguous();
  const at::Tensor b = bias.defined() ? bias.contiguous() : at::Tensor();
  const bool differentiable =
      at::GradMode::is_enabled() &&
      (x.requires_grad() || weight.requires_grad() || (bias.defined() && bias.requires_grad()));
  at::Tensor y = differentiable
                     ? LinearFunction::apply(rows, w, b.defined() ? b : at::empty({0}, w.options()))
                     : forward_product(rows, w, b);
  std::vector<int64_t> shape(x.sizes().begin(), x.sizes().end());
  shape.back() = weight.size(0);
  return y.view(shape);
}

}  // namespace trajcat::nn
