#include "trajcat/data/video.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "data/ffmpeg_library.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

const ffmpeg::Library& av() { return ffmpeg::library(); }

std::string av_message(int code) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {0};
  av().av_strerror(code, text, sizeof text);
  return text;
}

struct FormatCloser {
  void operator()(AVFormatContext* c) const { av().avformat_close_input(&c); }
};
struct CodecFreer {
  void operator()(AVCodecContext* c) const { av().avcodec_free_context(&c); }
};
struct FrameFreer {
  void operator()(AVFrame* f) const { av().av_frame_free(&f); }
};
struct PacketFreer {
  void operator()(AVPacket* p) const { av().av_packet_free(&p); }
};
struct ScaleFreer {
  void operator()(SwsContext* s) const { av().sws_freeContext(s); }
};

/// The open input, its decoder and the state of one decode pass.
class Decoder {
 public:
  Decoder(const std::string& path, const VideoDecodeOptions& options)
      : path_(path), options_(options) {
    av().av_log_set_level(AV_LOG_QUIET);  // errors are reported as trajcat::Error instead
    std::error_code ec;
    TRAJCAT_CHECK(std::filesystem::is_regular_file(path, ec), "'{}': no such video file", path);
    AVFormatContext* format = nullptr;
    const int rc = av().avformat_open_input(&format, path.c_str(), nullptr, nullptr);
    TRAJCAT_CHECK(rc >= 0, "'{}': not a readable video ({})", path, av_message(rc));
    format_.reset(format);
    const int info = av().avformat_find_stream_info(format, nullptr);
    TRAJCAT_CHECK(info >= 0, "'{}': cannot read the stream information ({})", path,
                  av_message(info));
    const AVCodec* codec = nullptr;
    stream_ = av().av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    TRAJCAT_CHECK(stream_ >= 0 && codec != nullptr,
                  "'{}': no video stream this FFmpeg can decode ({})", path, av_message(stream_));
    const AVStream* st = format->streams[stream_];
    codec_.reset(av().avcodec_alloc_context3(codec));
    TRAJCAT_CHECK(codec_ && av().avcodec_parameters_to_context(codec_.get(), st->codecpar) >= 0 &&
                      av().avcodec_open2(codec_.get(), codec, nullptr) >= 0,
                  "'{}': cannot open the {} decoder", path, codec->name);
    time_base_ = av_q2d(st->time_base);
    start_ = st->start_time == AV_NOPTS_VALUE ? 0 : st->start_time;
    fps_ = st->avg_frame_rate.den > 0 ? av_q2d(st->avg_frame_rate) : 0.0;
  }

  DecodedVideo run() {
    std::unique_ptr<AVPacket, PacketFreer> packet(av().av_packet_alloc());
    int64_t packets = 0;
    for (;;) {
      const int rc = av().av_read_frame(format_.get(), packet.get());
      if (rc == AVERROR_EOF) break;
      TRAJCAT_CHECK(rc >= 0,
                    "'{}': cannot read packet {} after frame {} ({}): truncated or "
                    "corrupt",
                    path_, packets, out_.times.size(), av_message(rc));
      if (packet->stream_index == stream_) {
        ++packets;
        send(packet.get());
      }
      av().av_packet_unref(packet.get());
    }
    send(nullptr);  // flush the decoder's delayed frames
    out_.path = path_;
    out_.fps = fps_;
    TRAJCAT_CHECK(!out_.times.empty(), "'{}': the video stream holds no decodable frame", path_);
    return std::move(out_);
  }

 private:
  void send(const AVPacket* packet) {
    const int rc = av().avcodec_send_packet(codec_.get(), packet);
    TRAJCAT_CHECK(rc >= 0 || rc == AVERROR_EOF, "'{}': corrupt video data at frame {} ({})", path_,
                  out_.times.size(), av_message(rc));
    std::unique_ptr<AVFrame, FrameFreer> frame(av().av_frame_alloc());
    for (;;) {
      const int got = av().avcodec_receive_frame(codec_.get(), frame.get());
      if (got == AVERROR(EAGAIN) || got == AVERROR_EOF) return;
      TRAJCAT_CHECK(got >= 0, "'{}': cannot decode frame {} ({})", path_, out_.times.size(),
                    av_message(got));
      keep(*frame);
      av().av_frame_unref(frame.get());
    }
  }

  /// Converts a decoded frame to RGB and appends it when it lies in [from_s, to_s).
  void keep(const AVFrame& frame) {
    const int64_t pts =
        frame.best_effort_timestamp == AV_NOPTS_VALUE ? frame.pts : frame.best_effort_timestamp;
    const double t = pts == AV_NOPTS_VALUE ? static_cast<double>(out_.times.size()) / fps_
                                           : static_cast<double>(pts - start_) * time_base_;
    const double tol = options_.tolerance_s;
    if (t < options_.from_s - tol || (options_.to_s >= 0 && t >= options_.to_s - tol)) return;
    ImageStream& s = out_.frames;
    if (s.frames == 0) {
      s.width = options_.width > 0 ? options_.width : frame.width;
      s.height = options_.height > 0 ? options_.height : frame.height;
      s.channels = 3;
    }
    scale_.reset(av().sws_getCachedContext(scale_.release(), frame.width, frame.height,
                                           static_cast<AVPixelFormat>(frame.format),
                                           static_cast<int>(s.width), static_cast<int>(s.height),
                                           AV_PIX_FMT_RGB24, SWS_AREA, nullptr, nullptr, nullptr));
    TRAJCAT_CHECK(scale_ != nullptr, "'{}': cannot convert frame {} ({}×{}) to RGB", path_,
                  out_.times.size(), frame.width, frame.height);
    s.pixels.resize(s.pixels.size() + static_cast<size_t>(s.frame_bytes()));
    uint8_t* dst[1] = {s.pixels.data() + s.frames * s.frame_bytes()};
    const int stride[1] = {static_cast<int>(s.width * 3)};
    av().sws_scale(scale_.get(), frame.data, frame.linesize, 0, frame.height, dst, stride);
    ++s.frames;
    out_.times.push_back(t);
  }

  std::string path_;
  VideoDecodeOptions options_;
  std::unique_ptr<AVFormatContext, FormatCloser> format_;
  std::unique_ptr<AVCodecContext, CodecFreer> codec_;
  std::unique_ptr<SwsContext, ScaleFreer> scale_;
  int stream_ = -1;
  double time_base_ = 0.0;
  int64_t start_ = 0;
  double fps_ = 0.0;
  DecodedVideo out_;
};

}  // namespace

DecodedVideo decode_video(const std::string& path, const VideoDecodeOptions& options) {
  TRAJCAT_CHECK(
      (options.width == 0) == (options.height == 0) && options.width >= 0 && options.height >= 0,
      "'{}': video size {}×{}: give both (or neither)", path, options.width, options.height);
  return Decoder(path, options).run();
}

ImageStream frames_at(const DecodedVideo& video, const std::vector<double>& times,
                      double tolerance_s, const std::string& where) {
  std::vector<int64_t> index(times.size());
  const std::vector<double>& have = video.times;
  for (size_t k = 0; k < times.size(); ++k) {
    const auto it = std::lower_bound(have.begin(), have.end(), times[k]);
    size_t best = it == have.end() ? have.size() - 1 : static_cast<size_t>(it - have.begin());
    if (best > 0 && std::abs(have[best - 1] - times[k]) < std::abs(have[best] - times[k])) --best;
    const double gap = std::abs(have[best] - times[k]);
    TRAJCAT_CHECK(gap <= tolerance_s,
                  "{}: step {} at {:.6f} s has no frame within {} s in '{}' (nearest frame {} at "
                  "{:.6f} s of {} frames{})",
                  where, k, times[k], tolerance_s, video.path, best, have[best], have.size(),
                  times[k] > have.back() ? ": the video is shorter than its steps" : "");
    index[k] = static_cast<int64_t>(best);
  }
  return pick_frames(video.frames, index);
}

}  // namespace trajcat::data
