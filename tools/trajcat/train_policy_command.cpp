// trajcat train-policy: trains a flow-matching policy (policy/policy_trainer.h) on
// demonstrations, predicting CAT latents (--repr cat), raw action chunks (--repr raw), a codec's
// code or its tokens; with --cameras from camera images too.

#include <memory>

#include <fmt/format.h>

#include "commands.h"
#include "device_flag.h"
#include "distributed_flags.h"
#include "flag_checks.h"
#include "list_flags.h"
#include "training_checks.h"
#include "trajcat/nn/distributed.h"
#include "trajcat/policy/policy_trainer.h"

namespace trajcat::cli {

namespace {

/// The command line beyond PolicyTrainOptions: list flags parsed in the callback.
struct TrainPolicyArgs {
  policy::PolicyTrainOptions o;
  std::string obs, cameras;
  bool overwrite = false;
  DistributedFlags dist;
};

/// --repr and what each representation needs (tokenizer, codec, decoding).
void add_representation_flags(CLI::App& cmd, policy::PolicyTrainOptions& o) {
  cmd.add_option("--repr", o.representation, "cat | raw | codec | fast | vq")
      ->capture_default_str();
  cmd.add_option("--tokenizer", o.tokenizer, "CAT checkpoint (with --repr cat)");
  cmd.add_option("--codec", o.codec,
                 "fitted codec file, e.g. from bench-codecs: continuous with --repr codec, a "
                 "fast / vq codec with --repr fast / vq");
  cmd.add_option("--temperature", o.temperature,
                 "fast / vq decoding: 0 = greedy, > 0 = sampled at this temperature")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  cmd.add_flag("--constrained-decoding", o.constrained_decoding,
               "fast / vq: generate only well-formed token streams (never undecodable)");
  cmd.add_option("--preset", o.preset, "tiny | small | base")->capture_default_str();
}

/// What the policy reads: low-dimensional streams, cameras and their encoders.
void add_observation_flags(CLI::App& cmd, TrainPolicyArgs& a) {
  policy::PolicyTrainOptions& o = a.o;
  cmd.add_option("--obs", a.obs,
                 "observation streams, comma-separated (default: every stream but states, "
                 "rewards, dones, joint_vel)");
  cmd.add_option("--cameras", a.cameras,
                 "cameras the policy sees, e.g. agentview,eye_in_hand (image streams of the "
                 "data; default obs then: the proprioceptive streams only)")
      ->check(name_list());
  cmd.add_option("--image-crop", o.image_crop,
                 "random-crop edge in pixels (-1: 90 % of the frame, 0: no crop)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 4096));
  cmd.add_option("--image-features", o.image_features,
                 "image encoder width (even; conv channels, keypoints / 2)")
      ->capture_default_str()
      ->check(CLI::Range(4, 1024));
  cmd.add_option("--init-encoders", o.init_encoders,
                 "start each camera's encoder from this image policy's (same camera name, "
                 "crop and width): pretrained weights");
  cmd.add_option("--episodes", o.episodes, "training episodes, e.g. 0-39 (default all)")
      ->check(episode_list());
  cmd.add_option("--window", o.window_s, "chunk window in seconds (0.01 to 60)")
      ->capture_default_str()
      ->check(seconds(kMinWindowS, kMaxWindowS));
}

/// Optimization, checkpoints and the run itself.
void add_optimization_flags(CLI::App& cmd, policy::PolicyTrainOptions& o) {
  cmd.add_option("--steps", o.steps, "optimizer steps")->capture_default_str()->check(count());
  cmd.add_option("--batch", o.batch, "windows per step")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd.add_option("--lr", o.lr, "peak learning rate")->capture_default_str();
  cmd.add_option("--lr-min", o.lr_min, "final learning rate of the cosine schedule")
      ->capture_default_str();
  cmd.add_option("--warmup", o.warmup, "linear warmup steps")
      ->capture_default_str()
      ->check(count(0));
  cmd.add_option("--weight-decay", o.weight_decay, "AdamW weight decay")->capture_default_str();
  cmd.add_option("--sample-steps", o.sample_steps, "Euler steps at inference")
      ->capture_default_str()
      ->check(count(1, 10000));
  cmd.add_option("--checkpoint-every", o.checkpoint_every, "steps between checkpoints")
      ->capture_default_str()
      ->check(count());
  cmd.add_option("--seed", o.seed, "random seed")->capture_default_str();
  cmd.add_option("--threads", o.threads, "CPU threads (0 or default: all cores)")->check(threads());
  add_device_flag(cmd, o.device);
  cmd.add_flag("--resume", o.resume, "continue from the checkpoint at --out");
  cmd.add_option("--stop-at", o.stop_at, "stop after this step, as if interrupted (then --resume)")
      ->check(count());
  cmd.add_flag("--quiet", o.quiet, "no progress output");
}

void run(TrainPolicyArgs& a) {
  policy::PolicyTrainOptions& o = a.o;
  if (!a.obs.empty()) o.obs = parse_string_list(a.obs);
  o.cameras = parse_string_list(a.cameras);
  std::vector<std::string> inputs = o.data;
  inputs.push_back(o.tokenizer);
  inputs.push_back(o.codec);
  inputs.push_back(o.init_encoders);
  check_training_outputs(o.out, inputs, o.resume, a.overwrite);
  if (a.dist.launch(o.threads)) return;  // --nproc: the ranks did the work
  o.distributed = a.dist.connect();
  if (!o.distributed->is_main()) o.quiet = true;
  policy::PolicyTrainResult r = policy::train_policy(o);
  if (!o.distributed->is_main()) return;
  fmt::print("trained {} steps in {:.1f} s (final loss {:.4f}) → {} (metrics: {})\n", r.step,
             r.wall_s, r.final_loss, o.out, r.metrics_path);
}

}  // namespace

void add_train_policy_command(CLI::App& app) {
  auto a = std::make_shared<TrainPolicyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "train-policy",
      "Train a policy: flow matching on CAT latents, raw chunks or a continuous codec, or an "
      "autoregressive head on FAST / VQ tokens");
  cmd->add_option("--data", a->o.data, "demonstration files (e.g. trajcat sim collect output)")
      ->required();
  cmd->add_option("--out", a->o.out, "checkpoint to write (atomic, checksummed)")
      ->capture_default_str();
  add_representation_flags(*cmd, a->o);
  add_observation_flags(*cmd, *a);
  add_optimization_flags(*cmd, a->o);
  add_overwrite_flag(*cmd, a->overwrite);
  a->dist.add_to(cmd);
  cmd->callback([a] { run(*a); });
}

}  // namespace trajcat::cli
