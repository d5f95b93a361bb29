#pragma once
/// MP4 output: raw RGB frames piped into an ffmpeg child process (H.264, yuv420p). The file is
/// written atomically: ffmpeg writes a temporary file that close() renames onto the target.
/// While a writer is open SIGPIPE is ignored, so an ffmpeg that dies makes write() fail with a
/// trajcat::Error instead of killing the process.

#include <memory>
#include <string>

#include "trajcat/sim/image.h"

namespace trajcat::sim {

class VideoWriter {
 public:
  /// Starts `ffmpeg` (found on PATH). width and height must be even (yuv420p). Throws
  /// trajcat::Error when ffmpeg cannot be started.
  VideoWriter(const std::string& path, int width, int height, double fps);
  /// Without close(), kills ffmpeg and removes the temporary file.
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Appends one frame of the size given at construction; throws trajcat::Error otherwise or
  /// when ffmpeg has stopped reading.
  void write(const Image& frame);
  /// Finishes the stream, waits for ffmpeg and renames the file into place. Throws
  /// trajcat::Error (with ffmpeg's exit status) when encoding failed.
  void close();

  int frames() const { return frames_; }

 private:
  struct Process;
  std::unique_ptr<Process> process_;
  std::string path_;
  int width_;
  int height_;
  int frames_ = 0;
};

}  // namespace trajcat::sim
