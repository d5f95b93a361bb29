#pragma once
/// Content fingerprints of files: SHA-256 (OpenSSL's libcrypto), as `sha256sum` prints it.
///
/// Not CRC-32: a trajcat checkpoint ends with the CRC-32 of everything before it and a fixed
/// end magic (core/checkpoint_file.h), so the CRC-32 of any whole checkpoint file is the same
/// constant (the CRC's residue) and cannot tell two checkpoints apart.

#include <string>

namespace trajcat {

/// SHA-256 of `bytes` as 64 lowercase hex digits.
std::string sha256_hex(const std::string& bytes);

/// SHA-256 of the file at `path` as 64 lowercase hex digits (what `sha256sum` prints). Throws
/// trajcat::Error naming the path when it cannot be read.
std::string file_sha256(const std::string& path);

}  // namespace trajcat
