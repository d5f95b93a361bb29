#include "trajcat/codec/codec_fit.h"

#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"

namespace trajcat::codec {

std::unique_ptr<ActionCodec> fit_codec_on_files(const std::string& name,
                                                const nlohmann::json& options,
                                                const std::vector<std::string>& files,
                                                const FitOptions& fit, double window_s,
                                                const std::string& out) {
  TRAJCAT_CHECK(!files.empty(), "fit-codec: no data files (--data)");
  std::unique_ptr<ActionCodec> codec = make_codec(name, options);
  data::Dataset all;
  all.format = "mixed";
  all.source = files.size() == 1 ? files.front() : "fit-codec data";
  data::LoadOptions lo;
  lo.load_observations = false;
  for (const std::string& path : files) {
    data::Dataset ds = data::load_dataset(path, lo);
    TRAJCAT_CHECK(
        all.episodes.empty() || ds.episodes.empty() || ds.action_dim() == all.action_dim(),
        "fit-codec: '{}' has {}-dimensional actions, '{}' {}", path, ds.action_dim(), files.front(),
        all.action_dim());
    for (auto& e : ds.episodes) all.episodes.push_back(std::move(e));
  }
  all.validate();
  data::ChunkSpec spec;
  spec.window_s = window_s;
  data::ChunkSampler sampler(std::move(all), spec, fit.seed);
  codec->fit(sampler, fit);
  codec->save(out);
  return codec;
}

}  // namespace trajcat::codec
