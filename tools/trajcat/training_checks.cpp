#include "training_checks.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "trajcat/codec/cat_config.h"
#include "trajcat/core/error.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/data/chunk_sampler.h"
#include "trajcat/data/dataset_io.h"

namespace trajcat::cli {

std::string metrics_path_beside(const std::string& checkpoint) {
  std::filesystem::path p(checkpoint);
  return (p.parent_path() / (p.stem().string() + ".metrics.jsonl")).string();
}

void check_training_outputs(const std::string& out, const std::vector<std::string>& inputs,
                            bool resume, bool overwrite) {
  TRAJCAT_CHECK(!out.empty(), "no output checkpoint given (--out)");
  check_output({"--out", out, FileKind::kCheckpoint}, inputs, overwrite);
  check_output({"--out's metrics file", metrics_path_beside(out), FileKind::kJson}, inputs,
               overwrite);
  std::error_code ec;
  TRAJCAT_CHECK(!resume || std::filesystem::exists(out, ec),
                "--resume: there is no checkpoint '{}' to resume from", out);
}

double estimate_cat_step_bytes(int64_t layers, int64_t heads, int64_t d_model, int64_t k,
                               int64_t batch, int64_t n) {
  const double l = static_cast<double>(n + k);
  return static_cast<double>(layers) * static_cast<double>(batch) *
         (3.0 * static_cast<double>(heads) * l * l + 16.0 * l * static_cast<double>(d_model)) * 4.0;
}

namespace {

std::vector<double> training_rates(const codec::CatTrainOptions& o) {
  if (!o.fs_mix.empty()) return o.fs_mix;
  std::vector<double> rates;
  for (const std::string& path : o.data) {
    data::LoadOptions lo;
    lo.fs = o.input_fs;
    lo.load_observations = false;
    lo.episodes = data::EpisodeSelection::parse(o.episodes);
    for (double fs : data::load_dataset(path, lo).rates()) rates.push_back(fs);
  }
  return rates;
}

int64_t get_or(const nlohmann::json& overrides, const char* key, int64_t fallback) {
  return overrides.contains(key) && overrides[key].is_number_integer()
             ? overrides[key].get<int64_t>()
             : fallback;
}

}  // namespace

void check_cat_memory(const codec::CatTrainOptions& o) {
  codec::CatConfig c = codec::CatConfig::preset(o.preset);
  const nlohmann::json& x = o.config_overrides;
  const int64_t layers =
      get_or(x, "encoder_layers", c.encoder_layers) + get_or(x, "decoder_layers", c.decoder_layers);
  const int64_t heads = get_or(x, "heads", c.heads);
  const int64_t d = get_or(x, "d_model", c.d_model);
  const int64_t k = get_or(x, "num_latents", c.num_latents);
  data::ChunkSpec spec;
  spec.window_s = o.window_s;
  if (o.chunk > 0) spec.chunk_size = o.chunk;
  const std::vector<double> rates = o.chunk > 0 ? std::vector<double>{1.0} : training_rates(o);
  if (rates.empty()) return;
  const double fs = *std::max_element(rates.begin(), rates.end());
  const double n = o.chunk > 0 ? static_cast<double>(o.chunk) : std::round(fs * o.window_s);
  const double bytes =
      estimate_cat_step_bytes(layers, heads, d, k, o.batch, static_cast<int64_t>(n));
  const double memory =
      static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * static_cast<double>(::sysconf(_SC_PAGESIZE));
  if (memory > 0 && bytes > 0.5 * memory) {
    const std::string what = o.chunk > 0 ? fmt::format("--chunk {}:", o.chunk)
                                         : fmt::format(
                                               "--window {:g} s at {:g} Hz is N = {:g} "
                                               "steps per chunk:",
                                               o.window_s, fs, n);
    fail(
        "{} one training step would need about {:.1f} GB (batch {}, preset {}), more than half "
        "of this machine's {:.1f} GB: use a shorter window, --chunk or a smaller --batch",
        what, bytes / 1e9, o.batch, o.preset, memory / 1e9);
  }
}

}  // namespace trajcat::cli
