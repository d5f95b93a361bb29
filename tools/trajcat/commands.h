#pragma once
/// Each trajcat subcommand registers itself on the CLI11 app; its callback does the work and
/// throws trajcat::Error on bad input (main prints it and exits 1).

#include <CLI/CLI.hpp>

namespace trajcat::cli {

void add_inspect_command(CLI::App& app);
void add_convert_command(CLI::App& app);
void add_resample_command(CLI::App& app);
/// tasks, collect, replay, render, expert-eval.
void add_sim_command(CLI::App& app);
void add_train_tokenizer_command(CLI::App& app);
/// info, encode, decode, eval-recon.
void add_tokenizer_commands(CLI::App& app);
void add_bench_codecs_command(CLI::App& app);
/// fit-codec: one codec fitted on datasets and saved (for train-policy --codec).
void add_fit_codec_command(CLI::App& app);
void add_train_policy_command(CLI::App& app);
/// eval (in process, or through a policy server with --server).
void add_eval_command(CLI::App& app);
/// serve: the gRPC policy server (built with gRPC only).
void add_serve_command(CLI::App& app);
/// freq-sweep.
void add_experiment_command(CLI::App& app);

}  // namespace trajcat::cli
