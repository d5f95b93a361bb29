#include "trajcat/data/dataset_wire.h"

#include <cstdint>
#include <cstring>

#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

constexpr char kMagic[8] = {'T', 'C', 'D', 'S', '3', 0, 0, 0};

class Writer {
 public:
  void u64(uint64_t v) {
    char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<char>((v >> (8 * i)) & 0xff);
    out_.append(b, 8);
  }
  void i64(int64_t v) { u64(static_cast<uint64_t>(v)); }
  void f64(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, 8);
    u64(bits);
  }
  void str(const std::string& s) {
    u64(s.size());
    out_ += s;
  }
  void matrix(const Array2f& m) {
    i64(m.rows);
    i64(m.cols);
    u64(m.values.size());
    out_.append(reinterpret_cast<const char*>(m.values.data()), m.values.size() * sizeof(float));
  }
  void image(const ImageStream& m) {
    i64(m.frames);
    i64(m.height);
    i64(m.width);
    i64(m.channels);
    u64(m.pixels.size());
    out_.append(reinterpret_cast<const char*>(m.pixels.data()), m.pixels.size());
  }
  void raw(const char* p, size_t n) { out_.append(p, n); }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(std::string_view bytes, const std::string& what) : bytes_(bytes), what_(what) {}

  uint64_t u64() {
    need(8, "an integer");
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) {
      v |= static_cast<uint64_t>(static_cast<unsigned char>(bytes_[pos_ + i])) << (8 * i);
    }
    pos_ += 8;
    return v;
  }
  int64_t i64() { return static_cast<int64_t>(u64()); }
  double f64() {
    uint64_t bits = u64();
    double v;
    std::memcpy(&v, &bits, 8);
    return v;
  }
  /// A count of items each at least `min_item_bytes` long: refused when the rest cannot hold it.
  uint64_t count(size_t min_item_bytes, const char* field) {
    uint64_t n = u64();
    if (n > remaining() / (min_item_bytes == 0 ? 1 : min_item_bytes)) {
      fail("{}: corrupt dataset message: {} count {} exceeds the {} bytes left", what_, field, n,
           remaining());
    }
    return n;
  }
  std::string str(const char* field) {
    uint64_t n = count(1, field);
    std::string s(bytes_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  Array2f matrix(const char* field) {
    Array2f m;
    m.rows = i64();
    m.cols = i64();
    uint64_t n = count(sizeof(float), field);
    TRAJCAT_CHECK(m.rows >= 0 && m.cols >= 0 &&
                      (m.cols == 0 ? n == 0
                                   : static_cast<uint64_t>(m.rows) == n / m.cols &&
                                         n % static_cast<uint64_t>(m.cols) == 0),
                  "{}: corrupt dataset message: {} is {}×{} but holds {} values", what_, field,
                  m.rows, m.cols, n);
    m.values.resize(n);
    // An empty matrix has no buffer: memcpy must not see its null pointer, even for 0 bytes.
    if (n > 0) std::memcpy(m.values.data(), bytes_.data() + pos_, n * sizeof(float));
    pos_ += n * sizeof(float);
    return m;
  }
  ImageStream image(const char* field) {
    ImageStream m;
    m.frames = i64();
    m.height = i64();
    m.width = i64();
    m.channels = i64();
    const uint64_t n = count(1, field);
    TRAJCAT_CHECK(m.frames >= 0 && m.height >= 0 && m.width >= 0 && m.channels >= 0 &&
                      m.height < (1 << 20) && m.width < (1 << 20) && m.channels < 16 &&
                      (m.frame_bytes() == 0 ? n == 0
                                            : n % static_cast<uint64_t>(m.frame_bytes()) == 0 &&
                                                  n / static_cast<uint64_t>(m.frame_bytes()) ==
                                                      static_cast<uint64_t>(m.frames)),
                  "{}: corrupt dataset message: {} has shape {} but holds {} bytes", what_, field,
                  shape_text(m), n);
    m.pixels.resize(n);
    if (n > 0) std::memcpy(m.pixels.data(), bytes_.data() + pos_, n);
    pos_ += n;
    return m;
  }
  unsigned char byte() {
    need(1, "a byte");
    return static_cast<unsigned char>(bytes_[pos_++]);
  }
  void expect(const char* p, size_t n) {
    need(n, "the header");
    TRAJCAT_CHECK(std::memcmp(bytes_.data() + pos_, p, n) == 0,
                  "{}: corrupt dataset message: bad header", what_);
    pos_ += n;
  }
  size_t remaining() const { return bytes_.size() - pos_; }
  const std::string& what() const { return what_; }

 private:
  void need(size_t n, const char* item) {
    if (remaining() < n) {
      fail("{}: corrupt dataset message: truncated before {}", what_, item);
    }
  }
  std::string_view bytes_;
  const std::string& what_;
  size_t pos_ = 0;
};

void encode_episode(Writer& w, const Episode& e) {
  w.f64(e.fs);
  w.i64(e.index);
  w.str(e.task);
  w.str(e.source);
  w.matrix(e.actions);
  w.u64(e.action_kinds.size());
  for (ActionKind k : e.action_kinds) {
    char c = static_cast<char>(k);
    w.raw(&c, 1);
  }
  w.u64(e.action_names.size());
  for (const std::string& n : e.action_names) w.str(n);
  w.u64(e.observations.size());
  for (const auto& [name, m] : e.observations) {
    w.str(name);
    w.matrix(m);
  }
  w.u64(e.metadata.size());
  for (const auto& [key, value] : e.metadata) {
    w.str(key);
    w.str(value);
  }
  w.u64(e.timestamps.size());
  for (double t : e.timestamps) w.f64(t);
  w.u64(e.images.size());
  for (const auto& [name, m] : e.images) {
    w.str(name);
    w.image(m);
  }
}

Episode decode_episode(Reader& r) {
  Episode e;
  e.fs = r.f64();
  e.index = r.i64();
  e.task = r.str("task");
  e.source = r.str("source");
  e.actions = r.matrix("actions");
  const uint64_t kinds = r.count(1, "action kinds");
  for (uint64_t i = 0; i < kinds; ++i) {
    const unsigned char k = r.byte();
    TRAJCAT_CHECK(k <= static_cast<unsigned char>(ActionKind::kGripper),
                  "{}: corrupt dataset message: action kind {}", r.what(), k);
    e.action_kinds.push_back(static_cast<ActionKind>(k));
  }
  const uint64_t names = r.count(8, "action names");
  for (uint64_t i = 0; i < names; ++i) e.action_names.push_back(r.str("action name"));
  const uint64_t streams = r.count(32, "observation streams");
  for (uint64_t i = 0; i < streams; ++i) {
    std::string name = r.str("observation name");
    Array2f m = r.matrix("observation stream");
    TRAJCAT_CHECK(e.observations.emplace(std::move(name), std::move(m)).second,
                  "{}: corrupt dataset message: a repeated observation stream", r.what());
  }
  const uint64_t entries = r.count(16, "metadata");
  for (uint64_t i = 0; i < entries; ++i) {
    std::string key = r.str("metadata key");
    e.metadata[key] = r.str("metadata value");
  }
  const uint64_t stamps = r.count(8, "timestamps");
  e.timestamps.reserve(stamps);
  for (uint64_t i = 0; i < stamps; ++i) e.timestamps.push_back(r.f64());
  const uint64_t cameras = r.count(48, "image streams");
  for (uint64_t i = 0; i < cameras; ++i) {
    std::string name = r.str("image stream name");
    ImageStream m = r.image("image stream");
    TRAJCAT_CHECK(e.images.emplace(std::move(name), std::move(m)).second,
                  "{}: corrupt dataset message: a repeated image stream", r.what());
  }
  return e;
}

}  // namespace

std::string encode_dataset(const Dataset& dataset) {
  Writer w;
  w.raw(kMagic, sizeof kMagic);
  w.str(dataset.format);
  w.str(dataset.source);
  w.u64(dataset.episodes.size());
  for (const Episode& e : dataset.episodes) encode_episode(w, e);
  return w.take();
}

Dataset decode_dataset(std::string_view bytes, const std::string& what) {
  Reader r(bytes, what);
  r.expect(kMagic, sizeof kMagic);
  Dataset ds;
  ds.format = r.str("format");
  ds.source = r.str("source");
  // An episode takes at least 104 bytes (fixed fields and empty lengths).
  const uint64_t episodes = r.count(104, "episode");
  ds.episodes.reserve(episodes);
  for (uint64_t i = 0; i < episodes; ++i) ds.episodes.push_back(decode_episode(r));
  TRAJCAT_CHECK(r.remaining() == 0, "{}: corrupt dataset message: {} trailing bytes", what,
                r.remaining());
  return ds;
}

}  // namespace trajcat::data
