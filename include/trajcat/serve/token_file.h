#pragma once
/// The shared secret of `--token-file` (server and client): the file's first line, without
/// surrounding whitespace. Throws trajcat::Error naming the file when it cannot be read or the
/// line is empty.
#include <string>

namespace trajcat::serve {

std::string read_token_file(const std::string& path);

}  // namespace trajcat::serve
