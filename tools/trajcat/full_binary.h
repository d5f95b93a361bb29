#pragma once
/// The `trajcat` program is two executables. `trajcat` itself (the front) links only the data
/// layer, so `--version`, `inspect`, `convert` and `resample` start in milliseconds; every other
/// command (training, codecs, policies, the simulator, `--help`) needs libtorch or MuJoCo and is
/// handed, with the same arguments, to `trajcat-full` next to it, which has them all
/// (docs/performance.md, "Start-up").

namespace trajcat::cli {

/// True when the front answers `argv[1]` itself; false for anything the full binary handles
/// (including no command, `--help` and unknown commands, whose messages list every command).
bool front_handles(int argc, char** argv);

/// Replaces this process with trajcat-full (the directory of /proc/self/exe, or the path in
/// TRAJCAT_FULL_BINARY) on the same argv. Sets OMP_WAIT_POLICY=passive first unless the user
/// set OMP_WAIT_POLICY or GOMP_SPINCOUNT (what the full binary would otherwise re-execute
/// itself for). Returns only on failure, with exit status 1 after one `trajcat: error:` line.
int exec_full_binary(char** argv);

}  // namespace trajcat::cli
