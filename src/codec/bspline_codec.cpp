#include "trajcat/codec/bspline_codec.h"

#include <algorithm>
#include <cmath>

#include "codec/baseline_support.h"
#include "codec/codec_factories.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {
const std::string kName = "bspline";

/// Solves A X = B in place for symmetric positive definite A [m, m] and B [m, r] (row-major)
/// by Cholesky; returns false when A is not numerically positive definite.
bool cholesky_solve(std::vector<double>& a, std::vector<double>& b, int64_t m, int64_t r) {
  for (int64_t j = 0; j < m; ++j) {
    double diag = a[j * m + j];
    for (int64_t k = 0; k < j; ++k) diag -= a[j * m + k] * a[j * m + k];
    if (!(diag > 0.0)) return false;
    const double l = std::sqrt(diag);
    a[j * m + j] = l;
    for (int64_t i = j + 1; i < m; ++i) {
      double v = a[i * m + j];
      for (int64_t k = 0; k < j; ++k) v -= a[i * m + k] * a[j * m + k];
      a[i * m + j] = v / l;
    }
  }
  for (int64_t c = 0; c < r; ++c) {
    for (int64_t i = 0; i < m; ++i) {  // L y = b
      double v = b[i * r + c];
      for (int64_t k = 0; k < i; ++k) v -= a[i * m + k] * b[k * r + c];
      b[i * r + c] = v / a[i * m + i];
    }
    for (int64_t i = m - 1; i >= 0; --i) {  // Lᵀ x = y
      double v = b[i * r + c];
      for (int64_t k = i + 1; k < m; ++k) v -= a[k * m + i] * b[k * r + c];
      b[i * r + c] = v / a[i * m + i];
    }
  }
  return true;
}

struct BsplineOptions {
  int64_t control_points = 8;  ///< M, [1, 1024] and ≥ degree + 1
  int64_t degree = 3;          ///< p, [0, 7]
};

template <class Self, class Fields>
fields::For<Self, BsplineOptions> visit_fields(Self& o, Fields& f) {
  f("control_points", o.control_points);
  f("degree", o.degree);
}

double sample_u(int64_t t, int64_t n) {
  return n <= 1 ? 0.0 : static_cast<double>(t) / static_cast<double>(n - 1);
}

}  // namespace

BsplineCodec::BsplineCodec(const nlohmann::json& options) {
  const auto o = detail::parse_options<BsplineOptions>(kName, options);
  detail::check_option_range(kName, "degree", static_cast<double>(o.degree), 0, 7);
  detail::check_option_range(kName, "control_points", static_cast<double>(o.control_points), 1,
                             1024);
  degree_ = o.degree;
  control_points_ = o.control_points;
  TRAJCAT_CHECK(control_points_ >= degree_ + 1,
                "bspline codec: control_points ({}) must be at least degree + 1 ({})",
                control_points_, degree_ + 1);
  const int64_t m = control_points_, p = degree_;
  knots_.assign(static_cast<size_t>(m + p + 1), 0.0);
  const int64_t spans = m - p;
  for (int64_t i = 0; i < m + p + 1; ++i) {
    const int64_t j = std::clamp<int64_t>(i - p, 0, spans);
    knots_[static_cast<size_t>(i)] = static_cast<double>(j) / static_cast<double>(spans);
  }
}

std::unique_ptr<BsplineCodec> BsplineCodec::from_checkpoint(const CheckpointReader& reader) {
  auto codec = std::make_unique<BsplineCodec>(detail::read_options(reader));
  codec->normalizer_ = detail::read_normalizer(kName, reader);
  return codec;
}

nlohmann::json BsplineCodec::options() const {
  return fields::to_json(BsplineOptions{control_points_, degree_});
}

std::string BsplineCodec::label() const {
  return "bspline p=" + std::to_string(degree_) + " M=" + std::to_string(control_points_);
}

std::vector<double> BsplineCodec::basis(double u) const {
  const int64_t m = control_points_, p = degree_;
  u = std::clamp(u, 0.0, 1.0);
  // Knot span k with knots[k] ≤ u < knots[k+1], k in [p, m − 1] (u = 1 uses the last span).
  int64_t k = p;
  while (k < m - 1 && u >= knots_[static_cast<size_t>(k + 1)]) ++k;
  // Cox–de Boor, the p + 1 non-zero functions N_{k−p..k} (The NURBS Book, A2.2).
  std::vector<double> nz(static_cast<size_t>(p + 1), 0.0), left(nz.size()), right(nz.size());
  nz[0] = 1.0;
  for (int64_t j = 1; j <= p; ++j) {
    left[static_cast<size_t>(j)] = u - knots_[static_cast<size_t>(k + 1 - j)];
    right[static_cast<size_t>(j)] = knots_[static_cast<size_t>(k + j)] - u;
    double saved = 0.0;
    for (int64_t r = 0; r < j; ++r) {
      const double denom = right[static_cast<size_t>(r + 1)] + left[static_cast<size_t>(j - r)];
      const double tmp = denom > 0.0 ? nz[static_cast<size_t>(r)] / denom : 0.0;
      nz[static_cast<size_t>(r)] = saved + right[static_cast<size_t>(r + 1)] * tmp;
      saved = left[static_cast<size_t>(j - r)] * tmp;
    }
    nz[static_cast<size_t>(j)] = saved;
  }
  std::vector<double> out(static_cast<size_t>(m), 0.0);
  for (int64_t j = 0; j <= p; ++j) out[static_cast<size_t>(k - p + j)] = nz[static_cast<size_t>(j)];
  return out;
}

void BsplineCodec::fit(data::ChunkSampler& chunks, const FitOptions& /*options*/) {
  normalizer_ = detail::fit_normalizer(kName, chunks);
}

Code BsplineCodec::encode(const data::Array2f& chunk, double fs) const {
  detail::check_fitted(kName, fitted(), "encode");
  detail::check_rate(kName, fs);
  detail::check_chunk(kName, chunk, action_dim());
  data::Array2f x = chunk;
  normalizer_.normalize(x);
  const int64_t m = control_points_, n = x.rows, d_count = x.cols;
  Code code;
  code.shape = {m, d_count};
  if (n == 1) {  // one sample: the constant spline through it
    code.values.resize(static_cast<size_t>(m * d_count));
    for (int64_t i = 0; i < m; ++i) {
      for (int64_t d = 0; d < d_count; ++d)
        code.values[static_cast<size_t>(i * d_count + d)] = x.at(0, d);
    }
    return code;
  }
  // Normal equations BᵀB c = Bᵀx, B [N, M] the basis at the sample times.
  std::vector<double> ata(static_cast<size_t>(m * m), 0.0), atb(static_cast<size_t>(m * d_count));
  for (int64_t s = 0; s < n; ++s) {
    const std::vector<double> b = basis(sample_u(s, n));
    for (int64_t i = 0; i < m; ++i) {
      const double bi = b[static_cast<size_t>(i)];
      if (bi == 0.0) continue;
      for (int64_t j = 0; j < m; ++j)
        ata[static_cast<size_t>(i * m + j)] += bi * b[static_cast<size_t>(j)];
      for (int64_t d = 0; d < d_count; ++d) {
        atb[static_cast<size_t>(i * d_count + d)] += bi * static_cast<double>(x.at(s, d));
      }
    }
  }
  double trace = 0.0;
  for (int64_t i = 0; i < m; ++i) trace += ata[static_cast<size_t>(i * m + i)];
  if (n < m) {
    // Underdetermined: add a small penalty on the spline's second differences on a fine uniform
    // grid (zero for straight lines), so the smoothest fit through the samples is taken.
    const int64_t grid = 4 * m + 1;
    std::vector<double> penalty(static_cast<size_t>(m * m), 0.0);
    std::vector<double> b0 = basis(0.0), b1 = basis(1.0 / static_cast<double>(grid - 1)),
                        r(static_cast<size_t>(m));
    for (int64_t g = 2; g < grid; ++g) {
      const std::vector<double> b2 = basis(static_cast<double>(g) / static_cast<double>(grid - 1));
      for (int64_t i = 0; i < m; ++i) {
        const size_t ui = static_cast<size_t>(i);
        r[ui] = b0[ui] - 2.0 * b1[ui] + b2[ui];
      }
      for (int64_t i = 0; i < m; ++i) {
        for (int64_t j = 0; j < m; ++j) {
          penalty[static_cast<size_t>(i * m + j)] +=
              r[static_cast<size_t>(i)] * r[static_cast<size_t>(j)];
        }
      }
      b0 = std::move(b1);
      b1 = b2;
    }
    double penalty_trace = 0.0;
    for (int64_t i = 0; i < m; ++i) penalty_trace += penalty[static_cast<size_t>(i * m + i)];
    const double lambda = penalty_trace > 0.0 ? 1e-6 * trace / penalty_trace : 0.0;
    for (size_t i = 0; i < penalty.size(); ++i) ata[i] += lambda * penalty[i];
  }
  // A relative 1e-12 ridge keeps Cholesky safe without affecting float results.
  for (int64_t i = 0; i < m; ++i) {
    ata[static_cast<size_t>(i * m + i)] += 1e-12 * trace / static_cast<double>(m) + 1e-300;
  }
  std::vector<double> a_copy = ata, b_copy = atb;
  if (!cholesky_solve(a_copy, b_copy, m, d_count)) {
    for (int64_t i = 0; i < m; ++i) ata[static_cast<size_t>(i * m + i)] += 1e-6 * trace / m + 1e-12;
    a_copy = ata;
    b_copy = atb;
    TRAJCAT_CHECK(cholesky_solve(a_copy, b_copy, m, d_count),
                  "bspline codec: least-squares system is singular for a {}-step chunk", n);
  }
  code.values.resize(b_copy.size());
  for (size_t i = 0; i < b_copy.size(); ++i) code.values[i] = static_cast<float>(b_copy[i]);
  return code;
}

data::Array2f BsplineCodec::decode(const Code& code, double fs, int64_t n) const {
  detail::check_fitted(kName, fitted(), "decode");
  detail::check_rate(kName, fs);
  detail::check_steps(kName, n);
  const int64_t D = action_dim(), m = control_points_;
  detail::check_continuous_code(kName, code, m, D);
  data::Array2f out(n, D);
  for (int64_t t = 0; t < n; ++t) {
    const std::vector<double> b = basis(sample_u(t, n));
    for (int64_t d = 0; d < D; ++d) {
      double v = 0.0;
      for (int64_t i = 0; i < m; ++i) {
        v += b[static_cast<size_t>(i)] *
             static_cast<double>(code.values[static_cast<size_t>(i * D + d)]);
      }
      out.at(t, d) = static_cast<float>(v);
    }
  }
  normalizer_.denormalize(out);
  return out;
}

double BsplineCodec::code_size(double fs, int64_t n) const {
  detail::check_fitted(kName, fitted(), "code_size");
  detail::check_rate(kName, fs);
  detail::check_steps(kName, n);
  return static_cast<double>(control_points_ * action_dim());
}

void BsplineCodec::save_state(CheckpointWriter& writer) const {
  detail::put_normalizer(writer, normalizer_);
}

std::unique_ptr<ActionCodec> make_bspline_codec(const nlohmann::json& options) {
  return std::make_unique<BsplineCodec>(options);
}

std::unique_ptr<ActionCodec> load_bspline_codec(const CheckpointReader& reader) {
  return BsplineCodec::from_checkpoint(reader);
}

}  // namespace trajcat::codec
