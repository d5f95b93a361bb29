#include "support/video_test_writer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include "trajcat/core/error.h"

#define CHECK_AV(call, bound) TRAJCAT_CHECK((call) >= (bound), "FFmpeg refused: {}", #call)

namespace trajcat::testing {

/// Frame k of the synthetic video: a bright bar at column 4k on a grey level 8k background, so
/// every frame is far from its neighbours.
std::vector<uint8_t> synthetic_frame(int k, int width, int height) {
  std::vector<uint8_t> rgb(static_cast<size_t>(width * height * 3));
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const bool bar = x / 4 == k % (width / 4);
      for (int c = 0; c < 3; ++c) {
        rgb[static_cast<size_t>((y * width + x) * 3 + c)] =
            static_cast<uint8_t>(bar ? 250 : (8 * k + 40 * c) % 200);
      }
    }
  }
  return rgb;
}

/// Writes `frames` synthetic frames at `fps` as an MP4 with `encoder` (libx264: H.264, or
/// libsvtav1: AV1, LeRobot's two codecs) at high quality.
void write_test_video(const std::string& path, int frames, int fps, int width, int height,
                      const char* encoder, int first_frame) {
  AVFormatContext* out = nullptr;
  CHECK_AV(avformat_alloc_output_context2(&out, nullptr, "mp4", path.c_str()), 0);
  const AVCodec* codec = avcodec_find_encoder_by_name(encoder);
  TRAJCAT_CHECK(codec != nullptr, "no {} encoder in this FFmpeg", encoder);
  AVStream* stream = avformat_new_stream(out, nullptr);
  AVCodecContext* enc = avcodec_alloc_context3(codec);
  enc->width = width;
  enc->height = height;
  enc->pix_fmt = AV_PIX_FMT_YUV420P;
  enc->time_base = AVRational{1, fps};
  enc->framerate = AVRational{fps, 1};
  enc->gop_size = 5;
  enc->max_b_frames = 0;
  if (std::string(encoder) == "libx264") {
    av_opt_set(enc->priv_data, "preset", "ultrafast", 0);
    av_opt_set(enc->priv_data, "tune", "zerolatency", 0);
    av_opt_set(enc->priv_data, "crf", "6", 0);
  } else {
    av_opt_set(enc->priv_data, "preset", "12", 0);
    av_opt_set(enc->priv_data, "crf", "8", 0);
  }
  if (out->oformat->flags & AVFMT_GLOBALHEADER) enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  CHECK_AV(avcodec_open2(enc, codec, nullptr), 0);
  CHECK_AV(avcodec_parameters_from_context(stream->codecpar, enc), 0);
  stream->time_base = enc->time_base;
  CHECK_AV(avio_open(&out->pb, path.c_str(), AVIO_FLAG_WRITE), 0);
  CHECK_AV(avformat_write_header(out, nullptr), 0);
  SwsContext* sws = sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height,
                                   AV_PIX_FMT_YUV420P, SWS_BICUBIC, nullptr, nullptr, nullptr);
  AVFrame* frame = av_frame_alloc();
  frame->format = enc->pix_fmt;
  frame->width = width;
  frame->height = height;
  CHECK_AV(av_frame_get_buffer(frame, 0), 0);
  AVPacket* packet = av_packet_alloc();
  auto drain = [&] {
    while (avcodec_receive_packet(enc, packet) == 0) {
      packet->duration = 1;  // one frame: else the MP4 edit list ends at the last frame's start
      av_packet_rescale_ts(packet, enc->time_base, stream->time_base);
      packet->stream_index = stream->index;
      av_interleaved_write_frame(out, packet);
    }
  };
  for (int k = 0; k < frames; ++k) {
    std::vector<uint8_t> rgb = synthetic_frame(first_frame + k, width, height);
    const uint8_t* src[1] = {rgb.data()};
    const int stride[1] = {width * 3};
    av_frame_make_writable(frame);
    sws_scale(sws, src, stride, 0, height, frame->data, frame->linesize);
    frame->pts = k;
    CHECK_AV(avcodec_send_frame(enc, frame), 0);
    drain();
  }
  avcodec_send_frame(enc, nullptr);
  drain();
  av_write_trailer(out);
  avio_closep(&out->pb);
  av_packet_free(&packet);
  av_frame_free(&frame);
  sws_freeContext(sws);
  avcodec_free_context(&enc);
  avformat_free_context(out);
}

}  // namespace trajcat::testing
