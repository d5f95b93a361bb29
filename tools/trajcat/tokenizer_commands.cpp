// trajcat info | encode | decode | eval-recon: using a trained CAT tokenizer.

#include <cmath>
#include <memory>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "device_flag.h"
#include "flag_checks.h"
#include "list_flags.h"
#include "load_flags.h"
#include "trajcat/codec/cat_tokenizer.h"
#include "trajcat/codec/cat_tokenizer_digest.h"
#include "trajcat/codec/recon_eval.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/message_text.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/data/resample.h"
#include "trajcat/data/timestamps.h"

namespace trajcat::cli {
namespace {

using nlohmann::json;

void set_threads(int threads) { at::set_num_threads(resolve_threads(threads)); }

struct TokenizerArgs {
  std::string ckpt;
  std::string data;
  std::string out;
  std::string latents;
  std::string rates;
  LoadFlags load;
  double fs = 0.0;
  int64_t n = 0;
  int64_t stride = 0;
  int threads = 0;
  std::string device = "cpu";
  std::string json_out;
  bool overwrite = false;
  codec::LatentRefineOptions refine;  ///< eval-recon
};

void print_info(const std::string& path, const codec::CatTokenizer& cat) {
  const json& t = cat.training();
  fmt::print("checkpoint:   {}\n", path);
  // What `experiment freq-sweep --cat-tokenizer` records; the same for the same tokenizer
  // trained again, unlike the file's own SHA-256.
  fmt::print("model sha256: {}\n", codec::cat_tokenizer_digest(path));
  fmt::print("parameters:   {}\n", cat.parameter_count());
  fmt::print("latents:      K = {} × D_z = {}\n", cat.num_latents(), cat.latent_dim());
  fmt::print("action dim:   {}\n", cat.action_dim());
  if (t.contains("step")) fmt::print("trained:      {} steps\n", t["step"].get<int64_t>());
  if (t.contains("options")) {
    const json& o = t["options"];
    fmt::print("data:         {}{}\n", fmt::join(o.value("data", std::vector<std::string>{}), ", "),
               o.value("balance", "none") == "files" ? " (balanced: an equal share per file)" : "");
    fmt::print("episodes:     train {}, held out {}\n",
               o.value("episodes", "").empty() ? "all" : o.value("episodes", ""),
               o.value("val_episodes", "").empty() ? "none" : o.value("val_episodes", ""));
    fmt::print("schedule:     batch {}, lr {} → {}, warmup {}, seed {}\n", o.value("batch", 0),
               o.value("lr", 0.0), o.value("lr_min", 0.0), o.value("warmup", 0),
               o.value("seed", 0));
  }
  const auto range = t.value("fs_range", std::vector<double>{});
  const auto rates = t.value("rates", std::vector<double>{});
  if (range.size() == 2) {
    const bool per_batch = t.value("options", json::object()).value("fs_range_per_batch", false);
    fmt::print("rates:        {:g}-{:g} Hz, drawn log-uniformly per {}\n", range[0], range[1],
               per_batch ? "batch" : "window");
  } else if (!rates.empty()) {
    fmt::print("rates:        {} Hz\n", fmt::join(rates, ", "));
  }
  if (t.value("chunk", 0) > 0) {
    fmt::print("chunk:        {} steps\n", t["chunk"].get<int64_t>());
  } else {
    fmt::print("window:       {} s\n", t.value("window_s", 1.0));
  }
  fmt::print("config:       {}\n", cat.config().to_json().dump());
  if (t.contains("last_validation") && !t["last_validation"].is_null()) {
    for (const auto& m : t["last_validation"]) {
      fmt::print("held-out:     {:g} Hz nmse {:.5f}\n", m["fs"].get<double>(),
                 m["nmse"].get<double>());
    }
  }
}

void encode_dataset(const TokenizerArgs& a) {
  codec::CatTokenizer cat = codec::CatTokenizer::load(a.ckpt, a.device);
  data::Dataset ds = a.load.load(a.data);
  TRAJCAT_CHECK(ds.action_dim() == cat.action_dim(),
                "'{}' has action dimension {}, the tokenizer '{}' was trained on {}", a.data,
                ds.action_dim(), a.ckpt, cat.action_dim());
  json chunks = json::array();
  for (const data::Episode& e : ds.episodes) {
    const int64_t n = cat.steps_for(e.fs);
    const int64_t stride = a.stride > 0 ? a.stride : n;
    for (int64_t start = 0; start < e.num_frames(); start += stride) {
      const int64_t len = std::min(n, e.num_frames() - start);
      data::Array2f chunk(n, e.action_dim());
      for (int64_t t = 0; t < n; ++t) {
        const float* src = e.actions.row(start + std::min(t, len - 1));
        std::copy(src, src + e.action_dim(), chunk.row(t));
      }
      // A timestamped (jittered) episode is encoded at its steps' actual times; padded steps
      // continue at the nominal step.
      std::vector<double> times = data::relative_times(e.timestamps, e.fs, start, n);
      at::Tensor z =
          e.has_timestamps() ? cat.encode_at(chunk, times, e.fs) : cat.encode(chunk, e.fs);
      json rows = json::array();
      for (int64_t k = 0; k < z.size(0); ++k) {
        at::Tensor row = z[k].contiguous();
        rows.push_back(
            std::vector<float>(row.data_ptr<float>(), row.data_ptr<float>() + row.numel()));
      }
      json c = {{"episode", e.index}, {"start", start}, {"t0", e.time_of(start)},
                {"fs", e.fs},         {"n", n},         {"valid", len},
                {"latents", rows}};
      if (e.has_timestamps()) {
        c["timestamps"] = std::vector<double>(times.begin(), times.begin() + len);
      }
      chunks.push_back(std::move(c));
    }
  }
  json out = {{"format", "trajcat.latents"},
              {"version", 1},
              {"tokenizer", a.ckpt},
              {"source", a.data},
              {"K", cat.num_latents()},
              {"latent_dim", cat.latent_dim()},
              {"chunks", chunks}};
  write_file_atomic(a.out, out.dump());
  fmt::print("encoded {} chunks of {} episodes → {} (K = {}, D_z = {})\n", chunks.size(),
             ds.episodes.size(), a.out, cat.num_latents(), cat.latent_dim());
}

void decode_latents(const TokenizerArgs& a) {
  codec::CatTokenizer cat = codec::CatTokenizer::load(a.ckpt, a.device);
  json in;
  try {
    in = json::parse(read_file(a.latents));
  } catch (const json::exception& e) {
    fail("'{}' is not valid latents JSON: {}", a.latents, describe_json_error(e));
  }
  TRAJCAT_CHECK(in.value("format", "") == "trajcat.latents",
                "'{}' is not a trajcat latents file (from trajcat encode)", a.latents);
  std::string csv = "episode,start,time";
  for (int64_t d = 0; d < cat.action_dim(); ++d) csv += fmt::format(",action_{}", d);
  csv += "\n";
  int64_t count = 0;
  for (const auto& c : in.at("chunks")) {
    auto rows = c.at("latents").get<std::vector<std::vector<float>>>();
    TRAJCAT_CHECK(static_cast<int64_t>(rows.size()) == cat.num_latents() &&
                      static_cast<int64_t>(rows.front().size()) == cat.latent_dim(),
                  "'{}' chunk {}: latents are {}×{}, the tokenizer expects {}×{}", a.latents, count,
                  rows.size(), rows.empty() ? 0 : rows.front().size(), cat.num_latents(),
                  cat.latent_dim());
    at::Tensor z = at::empty({cat.num_latents(), cat.latent_dim()}, at::kFloat);
    for (size_t k = 0; k < rows.size(); ++k) {
      std::copy(rows[k].begin(), rows[k].end(), z[static_cast<int64_t>(k)].data_ptr<float>());
    }
    const double fs = a.fs > 0 ? a.fs : c.at("fs").get<double>();
    // Chunks of timestamped episodes decode at their recorded times unless --fs or --n asks
    // for a uniform grid.
    std::vector<double> times;
    data::Array2f actions;
    if (c.contains("timestamps") && a.fs == 0.0 && a.n == 0) {
      times = c.at("timestamps").get<std::vector<double>>();
      actions = cat.decode_at(z, times, fs);
    } else {
      const int64_t n = a.n > 0 ? a.n : cat.steps_for(fs);
      for (int64_t t = 0; t < n; ++t) times.push_back(static_cast<double>(t) / fs);
      actions = cat.decode(z, fs, n);
    }
    const double t0 = c.contains("t0") ? c.at("t0").get<double>()
                                       : c.at("start").get<double>() / c.at("fs").get<double>();
    for (size_t t = 0; t < times.size(); ++t) {
      csv += fmt::format("{},{},{:.6f}", c.at("episode").get<int64_t>(),
                         c.at("start").get<int64_t>(), t0 + times[t]);
      for (int64_t d = 0; d < actions.cols; ++d) {
        csv += fmt::format(",{:.9g}", actions.at(static_cast<int64_t>(t), d));
      }
      csv += "\n";
    }
    ++count;
  }
  write_file_atomic(a.out, csv);
  fmt::print("decoded {} chunks → {}\n", count, a.out);
}

void eval_recon(const TokenizerArgs& a) {
  codec::CatTokenizer cat = codec::CatTokenizer::load(a.ckpt, a.device);
  data::Dataset native = a.load.load(a.data);
  TRAJCAT_CHECK(native.action_dim() == cat.action_dim(),
                "'{}' has action dimension {}, the tokenizer '{}' was trained on {}", a.data,
                native.action_dim(), a.ckpt, cat.action_dim());
  std::vector<double> rates = parse_number_list(a.rates, "--fs");
  data::ChunkSpec spec;
  const json& t = cat.training();
  if (t.value("chunk", 0) > 0) spec.chunk_size = t["chunk"].get<int64_t>();
  spec.window_s = t.value("window_s", 1.0);
  std::vector<double> trained = t.value("rates", std::vector<double>{});
  // A continuous-rate run (--fs-range) saw every rate of its range.
  std::vector<double> range = t.value("fs_range", std::vector<double>{});
  json results = json::array();
  fmt::print(
      "| rate (Hz) | seen in training | chunks | NMSE (recorded) | NMSE (clipped targets) | MAE | "
      "max abs error |\n");
  fmt::print("|---|---|---|---|---|---|---|\n");
  for (double fs : rates) {
    TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "--fs: rate {} Hz is not a positive number", fs);
    data::Dataset ds = data::resample(native, fs);
    const int64_t stride = a.stride > 0 ? a.stride : 1;
    codec::ReconMetrics m =
        codec::evaluate_reconstruction(cat.model(), cat.normalizer(), ds, spec, stride,
                                       /*batch_size=*/256, cat.rate_units(), a.refine);
    bool seen = std::find(trained.begin(), trained.end(), fs) != trained.end() ||
                (range.size() == 2 && fs >= range[0] && fs <= range[1]);
    fmt::print("| {:g} | {} | {} | {:.3e} | {:.3e} | {:.5g} | {:.5g} |\n", fs, seen ? "yes" : "no",
               m.chunks, m.nmse, m.nmse_clipped, m.mae, m.max_abs);
    json j = m.to_json();
    j["seen_in_training"] = seen;
    results.push_back(j);
  }
  if (!a.json_out.empty()) {
    json out = {{"tokenizer", a.ckpt},
                {"data", a.data},
                {"episodes", a.load.episodes},
                {"stride", a.stride > 0 ? a.stride : 1},
                {"refine_steps", a.refine.steps},
                {"refine_lr", a.refine.lr},
                {"results", results}};
    write_file_atomic(a.json_out, out.dump(2));
  }
}

void add_info_command(CLI::App& app) {
  auto a = std::make_shared<TokenizerArgs>();
  CLI::App* cmd =
      app.add_subcommand("info", "Show a CAT checkpoint: config, size, training data, rates");
  cmd->add_option("ckpt", a->ckpt, "CAT checkpoint")->required();
  cmd->callback([a] { print_info(a->ckpt, codec::CatTokenizer::load(a->ckpt)); });
}

void add_encode_command(CLI::App& app) {
  auto a = std::make_shared<TokenizerArgs>();
  CLI::App* cmd = app.add_subcommand("encode", "Encode a dataset's chunks into CAT latents (JSON)");
  cmd->add_option("--ckpt", a->ckpt, "CAT checkpoint")->required();
  cmd->add_option("--data", a->data, "dataset")->required();
  cmd->add_option("--out", a->out, "latents JSON to write")->required();
  cmd->add_option("--stride", a->stride, "steps between chunk starts (default: N, no overlap)")
      ->check(count());
  cmd->add_option("--threads", a->threads, "CPU threads (0 or default: all cores)")
      ->check(threads());
  add_device_flag(*cmd, a->device);
  a->load.add_to(*cmd);
  add_overwrite_flag(*cmd, a->overwrite);
  cmd->callback([a] {
    check_output({"--out", a->out, FileKind::kJson}, {a->ckpt, a->data}, a->overwrite);
    set_threads(a->threads);
    encode_dataset(*a);
  });
}

void add_decode_command(CLI::App& app) {
  auto a = std::make_shared<TokenizerArgs>();
  CLI::App* cmd =
      app.add_subcommand("decode", "Decode CAT latents (from encode) at any rate to CSV");
  cmd->add_option("--ckpt", a->ckpt, "CAT checkpoint")->required();
  cmd->add_option("--latents", a->latents, "latents JSON from trajcat encode")->required();
  cmd->add_option("--out", a->out, "CSV to write (episode, start, time, action_*)")->required();
  cmd->add_option("--fs", a->fs, "rate to decode at (default: each chunk's own)")->check(rate_hz());
  cmd->add_option("--n", a->n, "steps per chunk (default: the window at that rate)")
      ->check(count(1, kMaxChunkSteps));
  cmd->add_option("--threads", a->threads, "CPU threads (0 or default: all cores)")
      ->check(threads());
  add_device_flag(*cmd, a->device);
  add_overwrite_flag(*cmd, a->overwrite);
  cmd->callback([a] {
    check_output({"--out", a->out, FileKind::kCsv}, {a->ckpt, a->latents}, a->overwrite);
    TRAJCAT_CHECK(a->fs == 0.0 || (std::isfinite(a->fs) && a->fs > 0), "--fs {}: impossible rate",
                  a->fs);
    TRAJCAT_CHECK(a->n >= 0, "--n {}: must be positive", a->n);
    set_threads(a->threads);
    decode_latents(*a);
  });
}

void add_eval_recon_command(CLI::App& app) {
  auto a = std::make_shared<TokenizerArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval-recon", "Reconstruction error of a CAT checkpoint on a dataset at several rates");
  cmd->add_option("--ckpt", a->ckpt, "CAT checkpoint")->required();
  cmd->add_option("--data", a->data, "dataset")->required();
  cmd->add_option("--fs", a->rates, "rates to evaluate at, e.g. 10,20,30")
      ->required()
      ->check(rate_list());
  cmd->add_option("--stride", a->stride, "steps between evaluated windows (default 1)")
      ->check(count());
  cmd->add_option("--json", a->json_out, "write the metrics (incl. per-dimension MSE) as JSON");
  cmd->add_option("--refine-steps", a->refine.steps,
                  "Adam steps on each chunk's latents before decoding (latent refinement; "
                  "default 0: the encoder's latents)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--refine-lr", a->refine.lr, "step size of latent refinement (default 0.05)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threads", a->threads, "CPU threads (0 or default: all cores)")
      ->check(threads());
  add_device_flag(*cmd, a->device);
  a->load.add_to(*cmd, "--input-fs");
  add_overwrite_flag(*cmd, a->overwrite);
  cmd->callback([a] {
    check_output({"--json", a->json_out, FileKind::kJson}, {a->ckpt, a->data}, a->overwrite);
    set_threads(a->threads);
    eval_recon(*a);
  });
}

}  // namespace

void add_tokenizer_commands(CLI::App& app) {
  add_info_command(app);
  add_encode_command(app);
  add_decode_command(app);
  add_eval_recon_command(app);
}

}  // namespace trajcat::cli
