#pragma once
/// A fingerprint of what a CAT tokenizer file computes, for telling tokenizers apart
/// (`experiment freq-sweep --cat-tokenizer` records it).
///
/// Not the file's SHA-256: two runs of the same train-tokenizer command give byte-different
/// files (libtorch writes the AdamW state in an order that follows memory addresses) holding the
/// same tokenizer, and the training record names the output path.

#include <string>

namespace trajcat::codec {

/// SHA-256, as 64 lowercase hex digits, of the sections that decide what the tokenizer at `path`
/// computes: "config", "normalizer", "rate_units" (when present) and "model" (the weights it is
/// used with). The training record, the optimizer state and "training_model" are left out.
/// Throws trajcat::Error naming the file when it is not a readable checkpoint (checksums
/// verified) or has no config or model section.
std::string cat_tokenizer_digest(const std::string& path);

}  // namespace trajcat::codec
