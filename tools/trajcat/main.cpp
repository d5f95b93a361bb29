// trajcat: command-line tool over the trajcat library. Every subcommand lives in its own file
// and registers itself here; errors are printed on one line and exit non-zero.
//
// Built twice (tools/trajcat/CMakeLists.txt, full_binary.h): as `trajcat`, the front, with the
// data commands only (TRAJCAT_FRONT: no libtorch, no MuJoCo, fast start-up), which hands every
// other command to `trajcat-full`, built from the same sources with all of them.

#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "commands.h"
#include "full_binary.h"
#include "trajcat/core/error.h"
#include "trajcat/core/malloc_tuning.h"
#include "trajcat/core/message_text.h"

namespace {

/// Longest error line printed; longer messages are elided in the middle.
constexpr size_t kMaxMessage = 300;

void print_error(const std::string& message) {
  std::fprintf(stderr, "trajcat: error: %s\n", trajcat::printable(message, kMaxMessage).c_str());
}

}  // namespace

int main(int argc, char** argv) {
#ifdef TRAJCAT_FRONT
  if (!trajcat::cli::front_handles(argc, argv)) return trajcat::cli::exec_full_binary(argv);
#endif
  trajcat::tune_malloc_for_large_buffers();
  CLI::App app{
      "trajcat: trajectory-level continuous action representations (CAT) for robot "
      "learning"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "trajcat 0.1.0");
  spdlog::set_pattern("[%H:%M:%S] %v");
  trajcat::cli::add_inspect_command(app);
  trajcat::cli::add_convert_command(app);
  trajcat::cli::add_resample_command(app);
#ifndef TRAJCAT_FRONT
  trajcat::cli::add_sim_command(app);
#endif
#if defined(TRAJCAT_WITH_TORCH) && !defined(TRAJCAT_FRONT)
  trajcat::cli::add_train_tokenizer_command(app);
  trajcat::cli::add_tokenizer_commands(app);
  trajcat::cli::add_bench_codecs_command(app);
  trajcat::cli::add_fit_codec_command(app);
  trajcat::cli::add_train_policy_command(app);
  trajcat::cli::add_eval_command(app);
  trajcat::cli::add_experiment_command(app);
#endif
#if defined(TRAJCAT_WITH_SERVE) && !defined(TRAJCAT_FRONT)
  trajcat::cli::add_serve_command(app);
#endif
  if (argc > 1 && argv[1][0] != '-') {
    try {
      app.get_subcommand(argv[1]);
    } catch (const CLI::OptionNotFound&) {
      print_error(std::string("unknown command '") + argv[1] +
                  "' (trajcat --help lists the commands)");
      return 1;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // The flag library's own errors get the same one line and exit status as trajcat's.
    print_error(e.what());
    return 1;
  } catch (const trajcat::Error& e) {
    print_error(e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    print_error("out of memory (a flag asks for more than this machine has?)");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trajcat: internal error: %s\n",
                 trajcat::printable(e.what(), kMaxMessage).c_str());
    return 2;
  }
  return 0;
}
