#include "trajcat/sim/video_writer.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

#include <fmt/format.h>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat::sim {

/// The ffmpeg child: its pid, the write end of its stdin, the output reservation and the
/// SIGPIPE disposition to restore.
struct VideoWriter::Process {
  explicit Process(const std::string& path) : output(path) {}
  ~Process() {
    if (fd >= 0) ::close(fd);
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      int status = 0;
      ::waitpid(pid, &status, 0);
    }
    ::sigaction(SIGPIPE, &previous, nullptr);
  }
  AtomicFile output;
  pid_t pid = -1;
  int fd = -1;
  struct sigaction previous {};
};

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps)
    : path_(path), width_(width), height_(height) {
  TRAJCAT_CHECK(width > 0 && height > 0 && width % 2 == 0 && height % 2 == 0,
                "video '{}': frame size {}x{} must be positive and even (H.264 yuv420p)", path,
                width, height);
  TRAJCAT_CHECK(fps > 0, "video '{}': frame rate {} must be positive", path, fps);
  process_ = std::make_unique<Process>(path);
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  ::sigaction(SIGPIPE, &ignore, &process_->previous);

  const std::string size = fmt::format("{}x{}", width, height);
  const std::string rate = fmt::format("{}", fps);
  std::vector<std::string> args = {
      "ffmpeg",   "-hide_banner", "-loglevel", "error", "-y",      "-f",
      "rawvideo", "-pix_fmt",     "rgb24",     "-s",    size,      "-r",
      rate,       "-i",           "-",         "-c:v",  "libx264", "-pix_fmt",
      "yuv420p",  "-crf",         "20",        "-f",    "mp4",     process_->output.temp_path()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  int pipe_fds[2];
  TRAJCAT_CHECK(::pipe(pipe_fds) == 0, "video '{}': cannot create a pipe: {}", path,
                std::strerror(errno));
  pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(pipe_fds[0], STDIN_FILENO);
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    ::execvp("ffmpeg", argv.data());
    ::_exit(127);
  }
  ::close(pipe_fds[0]);
  if (pid < 0) {
    ::close(pipe_fds[1]);
    fail("video '{}': cannot start ffmpeg: {}", path, std::strerror(errno));
  }
  ::fcntl(pipe_fds[1], F_SETFD, FD_CLOEXEC);
  process_->pid = pid;
  process_->fd = pipe_fds[1];
}

VideoWriter::~VideoWriter() = default;

void VideoWriter::write(const Image& frame) {
  TRAJCAT_CHECK(process_ && process_->fd >= 0, "video '{}': write after close", path_);
  TRAJCAT_CHECK(frame.width == width_ && frame.height == height_,
                "video '{}': frame {} is {}x{}, expected {}x{}", path_, frames_, frame.width,
                frame.height, width_, height_);
  const uint8_t* data = frame.rgb.data();
  size_t left = frame.rgb.size();
  while (left > 0) {
    ssize_t n = ::write(process_->fd, data, left);
    if (n < 0 && errno == EINTR) continue;
    TRAJCAT_CHECK(n > 0,
                  "video '{}': ffmpeg stopped reading at frame {} ({}); is ffmpeg installed "
                  "with libx264?",
                  path_, frames_, std::strerror(errno));
    data += n;
    left -= static_cast<size_t>(n);
  }
  ++frames_;
}

void VideoWriter::close() {
  TRAJCAT_CHECK(process_ && process_->fd >= 0, "video '{}': closed twice", path_);
  ::close(process_->fd);
  process_->fd = -1;
  int status = 0;
  while (::waitpid(process_->pid, &status, 0) < 0 && errno == EINTR) {
  }
  process_->pid = -1;
  TRAJCAT_CHECK(
      WIFEXITED(status) && WEXITSTATUS(status) == 0, "video '{}': ffmpeg failed (exit status {}{})",
      path_, WIFEXITED(status) ? WEXITSTATUS(status) : -1,
      WIFEXITED(status) && WEXITSTATUS(status) == 127 ? ", ffmpeg not found on PATH" : "");
  process_->output.commit();
  process_.reset();
}

}  // namespace trajcat::sim
