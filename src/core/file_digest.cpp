#include "trajcat/core/file_digest.h"

#include <array>
#include <fstream>

#include <fmt/format.h>
#include <openssl/evp.h>

#include "trajcat/core/error.h"

namespace trajcat {
namespace {

/// Incremental SHA-256 through OpenSSL's EVP interface (one context per digest).
class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new()) {
    TRAJCAT_CHECK(ctx_ && EVP_DigestInit_ex(ctx_, EVP_sha256(), nullptr) == 1,
                  "SHA-256: OpenSSL could not start a digest");
  }
  ~Sha256() { EVP_MD_CTX_free(ctx_); }
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void update(const char* data, size_t size) {
    TRAJCAT_CHECK(EVP_DigestUpdate(ctx_, data, size) == 1, "SHA-256: OpenSSL digest update failed");
  }
  std::string hex() {
    std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
    unsigned int size = 0;
    TRAJCAT_CHECK(EVP_DigestFinal_ex(ctx_, digest.data(), &size) == 1,
                  "SHA-256: OpenSSL digest failed");
    std::string out;
    for (unsigned int i = 0; i < size; ++i) out += fmt::format("{:02x}", digest[i]);
    return out;
  }

 private:
  EVP_MD_CTX* ctx_;
};

}  // namespace

std::string sha256_hex(const std::string& bytes) {
  Sha256 h;
  h.update(bytes.data(), bytes.size());
  return h.hex();
}

std::string file_sha256(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  TRAJCAT_CHECK(in.good(), "'{}': cannot be read to fingerprint it", path);
  Sha256 h;
  std::array<char, 1 << 16> buffer{};
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    h.update(buffer.data(), static_cast<size_t>(in.gcount()));
  }
  TRAJCAT_CHECK(in.eof(), "'{}': read failed while fingerprinting it", path);
  return h.hex();
}

}  // namespace trajcat
