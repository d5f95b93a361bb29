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

bool cpu_float(const at::Tensor& t) {
  return t.defined() && t.is_cpu() && t.scalar_type() == at::kFloat && !t.is_sparse();
}

#ifdef TRAJCAT_WITH_ONEDNN
/// C [m, n] = beta · C + op(A) · op(B), row-major, op = transpose where asked; every operand
/// contiguous in its stored layout (A [m, k] or [k, m], B [k, n] or [n, k]).
void sgemm(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, const float* a,
           const float* b, float beta, float* c) {
  const int64_t lda = trans_a ? m : k, ldb = trans_b ? k : n;
  const dnnl_status_t status = dnnl_sgemm(trans_a ? 'T' : 'N', trans_b ? 'T' : 'N', m, n, k, 1.0f,
                                          a, lda, b, ldb, beta, c, n);
  TRAJCAT_CHECK(status == dnnl_success, "oneDNN sgemm [{} x {}] · [{} x {}] failed with status {}",
                m, k, k, n, static_cast<int>(status));
}
#endif

/// x [rows, in] · wᵀ [in, out] + bias, all contiguous; not differentiable.
at::Tensor forward_product(const at::Tensor& x, const at::Tensor& w, const at::Tensor& bias) {
  const int64_t rows = x.size(0), in = x.size(1), out = w.size(0);
  at::Tensor y = at::empty({rows, out}, x.options());
  // Not bias.expand(...).contiguous(): with one row that is the bias itself, which beta = 1
  // would then overwrite.
  if (bias.defined()) y.copy_(bias.expand({rows, out}));
#ifdef TRAJCAT_WITH_ONEDNN
  sgemm(false, true, rows, out, in, x.data_ptr<float>(), w.data_ptr<float>(),
        bias.defined() ? 1.0f : 0.0f, y.data_ptr<float>());
#else
  y = at::addmm(y, x, w.t(), bias.defined() ? 1 : 0);
#endif
  return y;
}

/// grad_y [rows, out] · w [out, in] → grad_x [rows, in].
at::Tensor input_gradient(const at::Tensor& grad_y, const at::Tensor& w) {
  at::Tensor grad_x = at::empty({grad_y.size(0), w.size(1)}, grad_y.options());
#ifdef TRAJCAT_WITH_ONEDNN
  sgemm(false, false, grad_y.size(0), w.size(1), w.size(0), grad_y.data_ptr<float>(),
        w.data_ptr<float>(), 0.0f, grad_x.data_ptr<float>());
#else
  at::mm_out(grad_x, grad_y, w);
#endif
  return grad_x;
}

/// grad_yᵀ [out, rows] · x [rows, in] → grad_w [out, in].
at::Tensor weight_gradient(const at::Tensor& grad_y, const at::Tensor& x) {
  at::Tensor grad_w = at::empty({grad_y.size(1), x.size(1)}, x.options());
#ifdef TRAJCAT_WITH_ONEDNN
  sgemm(true, false, grad_y.size(1), x.size(1), x.size(0), grad_y.data_ptr<float>(),
        x.data_ptr<float>(), 0.0f, grad_w.data_ptr<float>());
#else
  at::mm_out(grad_w, grad_y.t(), x);
#endif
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
