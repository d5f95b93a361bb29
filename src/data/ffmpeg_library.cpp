#include "data/ffmpeg_library.h"

#include <dlfcn.h>

#include <string>

#include "trajcat/core/error.h"

namespace trajcat::data::ffmpeg {
namespace {

#define TRAJCAT_STR2(x) #x
#define TRAJCAT_STR(x) TRAJCAT_STR2(x)

void* open_library(const char* name) {
  void* handle = dlopen(name, RTLD_NOW | RTLD_LOCAL);
  TRAJCAT_CHECK(handle != nullptr,
                "reading video needs FFmpeg's {} (Debian: the package of that name without "
                "'.so.'; scripts/setup.sh installs it): {}",
                name, dlerror());
  return handle;
}

template <typename F>
void resolve(void* handle, const char* library, const char* symbol, F& out) {
  out = reinterpret_cast<F>(dlsym(handle, symbol));
  TRAJCAT_CHECK(out != nullptr, "FFmpeg's {} has no {}: {}", library, symbol, dlerror());
}

Library load() {
  static const char* kUtil = "libavutil.so." TRAJCAT_STR(LIBAVUTIL_VERSION_MAJOR);
  static const char* kCodec = "libavcodec.so." TRAJCAT_STR(LIBAVCODEC_VERSION_MAJOR);
  static const char* kFormat = "libavformat.so." TRAJCAT_STR(LIBAVFORMAT_VERSION_MAJOR);
  static const char* kScale = "libswscale.so." TRAJCAT_STR(LIBSWSCALE_VERSION_MAJOR);
  void* util = open_library(kUtil);
  void* codec = open_library(kCodec);
  void* format = open_library(kFormat);
  void* scale = open_library(kScale);
  Library l{};
#define TRAJCAT_RESOLVE(handle, name, fn) resolve(handle, name, #fn, l.fn)
  TRAJCAT_RESOLVE(format, kFormat, avformat_open_input);
  TRAJCAT_RESOLVE(format, kFormat, avformat_find_stream_info);
  TRAJCAT_RESOLVE(format, kFormat, av_find_best_stream);
  TRAJCAT_RESOLVE(format, kFormat, av_read_frame);
  TRAJCAT_RESOLVE(format, kFormat, avformat_close_input);
  TRAJCAT_RESOLVE(codec, kCodec, avcodec_alloc_context3);
  TRAJCAT_RESOLVE(codec, kCodec, avcodec_parameters_to_context);
  TRAJCAT_RESOLVE(codec, kCodec, avcodec_open2);
  TRAJCAT_RESOLVE(codec, kCodec, avcodec_send_packet);
  TRAJCAT_RESOLVE(codec, kCodec, avcodec_receive_frame);
  TRAJCAT_RESOLVE(codec, kCodec, avcodec_free_context);
  TRAJCAT_RESOLVE(codec, kCodec, av_packet_alloc);
  TRAJCAT_RESOLVE(codec, kCodec, av_packet_unref);
  TRAJCAT_RESOLVE(codec, kCodec, av_packet_free);
  TRAJCAT_RESOLVE(util, kUtil, av_frame_alloc);
  TRAJCAT_RESOLVE(util, kUtil, av_frame_unref);
  TRAJCAT_RESOLVE(util, kUtil, av_frame_free);
  TRAJCAT_RESOLVE(util, kUtil, av_strerror);
  TRAJCAT_RESOLVE(util, kUtil, av_log_set_level);
  TRAJCAT_RESOLVE(scale, kScale, sws_getCachedContext);
  TRAJCAT_RESOLVE(scale, kScale, sws_scale);
  TRAJCAT_RESOLVE(scale, kScale, sws_freeContext);
#undef TRAJCAT_RESOLVE
  return l;
}

}  // namespace

const Library& library() {
  static const Library loaded = load();
  return loaded;
}

}  // namespace trajcat::data::ffmpeg
