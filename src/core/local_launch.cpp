#include "trajcat/core/local_launch.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <thread>

#include "trajcat/core/error.h"

extern char** environ;

namespace trajcat {
namespace {

/// Names the launcher sets: dropped from the inherited environment.
bool launcher_variable(const std::string& entry) {
  for (const char* name : {"RANK=", "WORLD_SIZE=", "LOCAL_RANK=", "LOCAL_WORLD_SIZE=",
                           "MASTER_ADDR=", "MASTER_PORT=", "GROUP_RANK=", "NODE_RANK="}) {
    if (entry.rfind(name, 0) == 0) return true;
  }
  return false;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return fmt::format("exited with status {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    return fmt::format("was killed by signal {} ({})", WTERMSIG(status),
                       strsignal(WTERMSIG(status)));
  }
  return fmt::format("ended with wait status {}", status);
}

bool failed(int status) { return !WIFEXITED(status) || WEXITSTATUS(status) != 0; }

/// fork + execve of /proc/self/exe; the child dies with the launcher.
pid_t spawn(const std::vector<std::string>& argv, const std::vector<std::string>& env) {
  std::vector<char*> argp, envp;
  for (const auto& a : argv) argp.push_back(const_cast<char*>(a.c_str()));
  argp.push_back(nullptr);
  for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  TRAJCAT_CHECK(pid >= 0, "--nproc: fork failed: {}", std::strerror(errno));
  if (pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    execve("/proc/self/exe", argp.data(), envp.data());
    _exit(127);
  }
  return pid;
}

}  // namespace

std::vector<std::string> own_arguments() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  TRAJCAT_CHECK(in.good(), "cannot read /proc/self/cmdline (the launcher needs Linux /proc)");
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> args;
  size_t start = 0;
  while (start < all.size()) {
    const size_t end = all.find('\0', start);
    args.push_back(all.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  if (!args.empty()) args.erase(args.begin());
  return args;
}

std::vector<std::string> without_option(const std::vector<std::string>& args,
                                        const std::string& name) {
  std::vector<std::string> out;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == name) {
      ++i;  // and its value
      continue;
    }
    if (args[i].rfind(name + "=", 0) == 0) continue;
    out.push_back(args[i]);
  }
  return out;
}

int free_tcp_port(const std::string& host) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  TRAJCAT_CHECK(fd >= 0, "--nproc: cannot open a socket to find a free port: {}",
                std::strerror(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = 0;
  if (inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    close(fd);
    throw Error(fmt::format("--nproc: '{}' is not an IPv4 address", host));
  }
  socklen_t len = sizeof(addr);
  const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
                  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0;
  const int err = errno;
  close(fd);
  TRAJCAT_CHECK(ok, "--nproc: cannot bind a port on {}: {}", host, std::strerror(err));
  return ntohs(addr.sin_port);
}

void launch_local_ranks(const LocalLaunchOptions& o) {
  TRAJCAT_CHECK(o.nproc >= 1, "--nproc {}: must be at least 1", o.nproc);
  const int port = o.master_port > 0 ? o.master_port : free_tcp_port(o.master_addr);
  std::vector<std::string> base_env;
  for (char** e = environ; *e != nullptr; ++e) {
    if (!launcher_variable(*e)) base_env.emplace_back(*e);
  }
  for (const auto& e : o.extra_env) base_env.push_back(e);
  std::vector<std::string> argv{"trajcat"};
  argv.insert(argv.end(), o.args.begin(), o.args.end());

  std::vector<pid_t> pids;
  auto stop_all = [&](int sig) {
    for (pid_t p : pids) {
      if (p > 0) kill(p, sig);
    }
  };
  for (int r = 0; r < o.nproc; ++r) {
    std::vector<std::string> env = base_env;
    env.push_back(fmt::format("RANK={}", r));
    env.push_back(fmt::format("LOCAL_RANK={}", r));
    env.push_back(fmt::format("WORLD_SIZE={}", o.nproc));
    env.push_back(fmt::format("LOCAL_WORLD_SIZE={}", o.nproc));
    env.push_back("MASTER_ADDR=" + o.master_addr);
    env.push_back(fmt::format("MASTER_PORT={}", port));
    try {
      pids.push_back(spawn(argv, env));
    } catch (...) {
      stop_all(SIGKILL);
      throw;
    }
  }

  // Wait; on the first failure stop the others, then collect everyone.
  int remaining = o.nproc;
  int first_failed = -1, first_status = 0;
  auto deadline = std::chrono::steady_clock::time_point::max();
  bool killed = false;
  while (remaining > 0) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, first_failed >= 0 ? WNOHANG : 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;  // ECHILD: nothing left
    }
    if (pid == 0) {  // stopping: waiting for the others to go
      if (!killed && std::chrono::steady_clock::now() > deadline) {
        stop_all(SIGKILL);
        killed = true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    for (size_t r = 0; r < pids.size(); ++r) {
      if (pids[r] != pid) continue;
      pids[r] = -1;
      --remaining;
      if (failed(status) && first_failed < 0) {
        first_failed = static_cast<int>(r);
        first_status = status;
        stop_all(SIGTERM);
        deadline = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(static_cast<int64_t>(o.stop_grace_s * 1000));
      }
    }
  }
  TRAJCAT_CHECK(first_failed < 0,
                "--nproc {}: rank {} {}; stopped the other ranks (its own error is printed "
                "above)",
                o.nproc, first_failed, describe_status(first_status));
}

}  // namespace trajcat
