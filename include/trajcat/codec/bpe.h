#pragma once
/// Byte-pair encoding over integer symbol sequences: the second stage of the FAST codec
/// (fast_codec.h). Hand-written because Debian ships no C++ BPE library that trains on arbitrary
/// alphabets (docs/development.md).
///
/// Symbols are the integers [0, alphabet_size). Token ids [0, alphabet_size) are the symbols
/// themselves; merge r (0-based) creates token alphabet_size + r standing for the concatenation
/// of its two parts, so vocab_size() = alphabet_size + merges. Training repeatedly merges the
/// most frequent adjacent pair of tokens (ties: the smallest (left, right) ids) until the
/// vocabulary is full or the best pair occurs fewer than min_frequency times; pairs never span
/// two training sequences, and overlapping occurrences (a a a) are merged left to right.
/// encode() applies the merges in rank order, leftmost first, which reproduces the training
/// segmentation exactly on training sequences. decode() expands tokens back to symbols.
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace trajcat::codec {

struct BpeMerge {
  int32_t left = 0;   ///< token id of the first part
  int32_t right = 0;  ///< token id of the second part
};

class Bpe {
 public:
  Bpe() = default;

  /// Trains on `sequences` (symbols in [0, alphabet_size)). vocab_size ≥ alphabet_size ≥ 1;
  /// at most 2^31 − 1 symbols in all. When `lengths` is given it receives the number of tokens
  /// each sequence encodes to. Throws trajcat::Error on a symbol outside the alphabet or bad
  /// sizes. Cost: O(S log S) for S symbols (pair counts updated incrementally).
  static Bpe train(const std::vector<std::vector<int32_t>>& sequences, int32_t alphabet_size,
                   int32_t vocab_size, int64_t min_frequency = 2,
                   std::vector<int64_t>* lengths = nullptr);
  /// Rebuilds from a merges list; throws trajcat::Error when a merge refers to a token that does
  /// not exist yet or repeats an earlier pair.
  static Bpe from_merges(int32_t alphabet_size, std::vector<BpeMerge> merges);

  int32_t alphabet_size() const { return alphabet_; }
  int32_t vocab_size() const { return alphabet_ + static_cast<int32_t>(merges_.size()); }
  const std::vector<BpeMerge>& merges() const { return merges_; }
  /// Symbols token `id` expands to (0 for an id outside [0, vocab_size)).
  int64_t token_length(int32_t id) const;

  /// Symbols → tokens. Throws trajcat::Error on a symbol outside [0, alphabet_size).
  std::vector<int32_t> encode(const std::vector<int32_t>& symbols) const;
  /// Tokens → symbols, never throwing: ids outside [0, vocab_size) are skipped (and counted in
  /// *unknown when given); expansion stops after max_symbols symbols (*truncated set).
  std::vector<int32_t> decode(const std::vector<int32_t>& tokens, int64_t max_symbols,
                              int64_t* unknown = nullptr, bool* truncated = nullptr) const;

  /// {"alphabet_size", "merges": [[left, right], ...]}.
  nlohmann::json to_json() const;
  /// Validates like from_merges(); throws trajcat::Error naming the field.
  static Bpe from_json(const nlohmann::json& json);

 private:
  void index();

  int32_t alphabet_ = 0;
  std::vector<BpeMerge> merges_;
  std::unordered_map<uint64_t, int32_t> rank_;  ///< pair key → merge index
  std::vector<int64_t> length_;                 ///< [vocab_size] symbols per token
};

}  // namespace trajcat::codec
