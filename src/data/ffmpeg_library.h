#pragma once
// Private to trajcat_data: the FFmpeg functions the video decoder calls, resolved from
// libavformat / libavcodec / libswscale / libavutil with dlopen at the first video read. Linking
// them would make every trajcat process — the front binary that answers `--version`, `inspect`
// and `convert` in milliseconds (docs/performance.md) — load ~110 more shared libraries (every
// codec libavcodec links) before doing anything. The sonames follow the major versions of the
// headers compiled against, so the struct layouts agree.

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}

namespace trajcat::data::ffmpeg {

struct Library {
  decltype(&::avformat_open_input) avformat_open_input;
  decltype(&::avformat_find_stream_info) avformat_find_stream_info;
  decltype(&::av_find_best_stream) av_find_best_stream;
  decltype(&::av_read_frame) av_read_frame;
  decltype(&::avformat_close_input) avformat_close_input;
  decltype(&::avcodec_alloc_context3) avcodec_alloc_context3;
  decltype(&::avcodec_parameters_to_context) avcodec_parameters_to_context;
  decltype(&::avcodec_open2) avcodec_open2;
  decltype(&::avcodec_send_packet) avcodec_send_packet;
  decltype(&::avcodec_receive_frame) avcodec_receive_frame;
  decltype(&::avcodec_free_context) avcodec_free_context;
  decltype(&::av_packet_alloc) av_packet_alloc;
  decltype(&::av_packet_unref) av_packet_unref;
  decltype(&::av_packet_free) av_packet_free;
  decltype(&::av_frame_alloc) av_frame_alloc;
  decltype(&::av_frame_unref) av_frame_unref;
  decltype(&::av_frame_free) av_frame_free;
  decltype(&::av_strerror) av_strerror;
  decltype(&::av_log_set_level) av_log_set_level;
  decltype(&::sws_getCachedContext) sws_getCachedContext;
  decltype(&::sws_scale) sws_scale;
  decltype(&::sws_freeContext) sws_freeContext;
};

/// The loaded functions (loaded once, thread-safe). Throws trajcat::Error naming the library
/// that is missing (Debian: libavformat59, libavcodec59, libswscale6, libavutil57).
const Library& library();

}  // namespace trajcat::data::ffmpeg
