#include "trajcat/codec/bpe.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <queue>
#include <unordered_map>
#include <utility>

#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {

/// A heap entry of the trainer: the count a pair had when pushed.
struct Candidate {
  int64_t count = 0;
  uint64_t key = 0;
  /// Max-heap order: larger count first, then the smaller key (smaller left, then right id).
  bool operator<(const Candidate& other) const {
    return count != other.count ? count < other.count : key > other.key;
  }
};

struct PairStats {
  int64_t count = 0;
  std::vector<int32_t> where;  ///< positions of the left token (may be stale; checked on use)
  int64_t stamp = -1;          ///< last merge step that queued this pair
};

constexpr int64_t kLengthCap = std::numeric_limits<int64_t>::max() / 4;

/// The pair (left, right) as one 64-bit key.
uint64_t pair_key(int32_t left, int32_t right) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(left)) << 32) | static_cast<uint32_t>(right);
}

/// Every training symbol in one array, the sequences as doubly linked lists through it (a
/// merge unlinks its right symbol; -1 ends a list).
struct LinkedSymbols {
  std::vector<int32_t> sym, prev, next;
  std::vector<int32_t> starts;  ///< first position of each sequence (-1: empty)
};

LinkedSymbols link_sequences(const std::vector<std::vector<int32_t>>& sequences,
                             int32_t alphabet_size) {
  int64_t total = 0;
  for (const auto& s : sequences) total += static_cast<int64_t>(s.size());
  TRAJCAT_CHECK(total < std::numeric_limits<int32_t>::max(),
                "bpe: {} training symbols is more than 2^31 - 1; train on fewer sequences", total);
  const size_t n = static_cast<size_t>(total);
  LinkedSymbols l{std::vector<int32_t>(n), std::vector<int32_t>(n), std::vector<int32_t>(n), {}};
  l.starts.reserve(sequences.size());
  int32_t pos = 0;
  for (size_t q = 0; q < sequences.size(); ++q) {
    const auto& s = sequences[q];
    l.starts.push_back(s.empty() ? -1 : pos);
    for (size_t i = 0; i < s.size(); ++i, ++pos) {
      TRAJCAT_CHECK(s[i] >= 0 && s[i] < alphabet_size,
                    "bpe: sequence {} symbol {} is {}, outside the alphabet [0, {})", q, i, s[i],
                    alphabet_size);
      const auto u = static_cast<size_t>(pos);
      l.sym[u] = s[i];
      l.prev[u] = i == 0 ? -1 : pos - 1;
      l.next[u] = i + 1 == s.size() ? -1 : pos + 1;
    }
  }
  return l;
}

/// The trainer's pair counts (with where each pair stands) and its max-heap of candidates.
class PairCounts {
 public:
  explicit PairCounts(const LinkedSymbols& l) {
    for (size_t i = 0; i < l.sym.size(); ++i) {
      if (l.next[i] < 0) continue;
      PairStats& p = pairs_[pair_key(l.sym[i], l.sym[static_cast<size_t>(l.next[i])])];
      ++p.count;
      p.where.push_back(static_cast<int32_t>(i));
    }
    for (const auto& [k, p] : pairs_) heap_.push({p.count, k});
  }

  /// The most frequent pair (smallest key on ties) if it occurs at least `min_frequency`
  /// times, removed from the table with the positions where it may stand; nullopt when none.
  std::optional<std::pair<uint64_t, std::vector<int32_t>>> pop_best(int64_t min_frequency) {
    while (!heap_.empty()) {
      const Candidate top = heap_.top();
      heap_.pop();
      auto it = pairs_.find(top.key);
      if (it == pairs_.end()) continue;
      const int64_t current = it->second.count;
      if (current != top.count) {
        // Counts only fall between pushes of a fresher entry, so re-queue the lower true count.
        if (current > 0 && current < top.count) heap_.push({current, top.key});
        continue;
      }
      if (current < min_frequency) return std::nullopt;  // the true maximum is too rare
      std::vector<int32_t> where = std::move(it->second.where);
      pairs_.erase(it);
      std::sort(where.begin(), where.end());
      return std::make_pair(top.key, std::move(where));
    }
    return std::nullopt;
  }

  /// Replaces every occurrence of (a, b) at `where` by `z` (merge number `step`), updating the
  /// neighbours' pair counts; then queues the pairs that changed.
  void merge(LinkedSymbols& l, int32_t a, int32_t b, int32_t z, int64_t step,
             const std::vector<int32_t>& where) {
    touched_.clear();
    for (const int32_t i : where) {
      const size_t ui = static_cast<size_t>(i);
      if (l.sym[ui] != a) continue;
      const int32_t j = l.next[ui];
      if (j < 0 || l.sym[static_cast<size_t>(j)] != b) continue;
      const int32_t p = l.prev[ui];
      const int32_t k = l.next[static_cast<size_t>(j)];
      if (p >= 0) decrement(pair_key(l.sym[static_cast<size_t>(p)], a));
      if (k >= 0) decrement(pair_key(b, l.sym[static_cast<size_t>(k)]));
      l.sym[ui] = z;
      l.sym[static_cast<size_t>(j)] = -1;
      l.next[ui] = k;
      if (k >= 0) l.prev[static_cast<size_t>(k)] = i;
      if (p >= 0) increment(pair_key(l.sym[static_cast<size_t>(p)], z), p, step);
      if (k >= 0) increment(pair_key(z, l.sym[static_cast<size_t>(k)]), i, step);
    }
    for (const uint64_t k : touched_) {
      const int64_t count = pairs_[k].count;
      if (count > 0) heap_.push({count, k});
    }
  }

 private:
  void decrement(uint64_t k) {
    auto it = pairs_.find(k);
    if (it != pairs_.end()) --it->second.count;
  }
  void increment(uint64_t k, int32_t at, int64_t step) {
    PairStats& p = pairs_[k];
    ++p.count;
    p.where.push_back(at);
    if (p.stamp != step) {
      p.stamp = step;
      touched_.push_back(k);
    }
  }

  std::unordered_map<uint64_t, PairStats> pairs_;
  std::priority_queue<Candidate> heap_;
  std::vector<uint64_t> touched_;
};

/// Tokens per sequence after the merges.
std::vector<int64_t> sequence_lengths(const LinkedSymbols& l) {
  std::vector<int64_t> lengths(l.starts.size(), 0);
  for (size_t q = 0; q < l.starts.size(); ++q) {
    for (int32_t i = l.starts[q]; i >= 0; i = l.next[static_cast<size_t>(i)]) ++lengths[q];
  }
  return lengths;
}

}  // namespace

Bpe Bpe::train(const std::vector<std::vector<int32_t>>& sequences, int32_t alphabet_size,
               int32_t vocab_size, int64_t min_frequency, std::vector<int64_t>* lengths) {
  TRAJCAT_CHECK(alphabet_size >= 1, "bpe: alphabet size must be at least 1, got {}", alphabet_size);
  TRAJCAT_CHECK(vocab_size >= alphabet_size,
                "bpe: vocab size {} is smaller than the alphabet ({} symbols)", vocab_size,
                alphabet_size);
  min_frequency = std::max<int64_t>(min_frequency, 1);
  LinkedSymbols symbols = link_sequences(sequences, alphabet_size);
  PairCounts counts(symbols);
  Bpe bpe;
  bpe.alphabet_ = alphabet_size;
  while (bpe.vocab_size() < vocab_size) {
    auto best = counts.pop_best(min_frequency);
    if (!best) break;
    const int32_t a = static_cast<int32_t>(best->first >> 32);
    const int32_t b = static_cast<int32_t>(best->first & 0xffffffffu);
    const int64_t step = static_cast<int64_t>(bpe.merges_.size());
    const int32_t z = bpe.vocab_size();
    bpe.merges_.push_back({a, b});
    counts.merge(symbols, a, b, z, step, best->second);
  }
  bpe.index();
  if (lengths) *lengths = sequence_lengths(symbols);
  return bpe;
}

Bpe Bpe::from_merges(int32_t alphabet_size, std::vector<BpeMerge> merges) {
  TRAJCAT_CHECK(alphabet_size >= 1, "bpe: alphabet size must be at least 1, got {}", alphabet_size);
  TRAJCAT_CHECK(
      merges.size() < static_cast<size_t>(std::numeric_limits<int32_t>::max() - alphabet_size),
      "bpe: {} merges is too many", merges.size());
  Bpe bpe;
  bpe.alphabet_ = alphabet_size;
  bpe.merges_ = std::move(merges);
  for (size_t r = 0; r < bpe.merges_.size(); ++r) {
    const BpeMerge& m = bpe.merges_[r];
    const int32_t limit = alphabet_size + static_cast<int32_t>(r);
    TRAJCAT_CHECK(m.left >= 0 && m.left < limit && m.right >= 0 && m.right < limit,
                  "bpe: merge {} ({}, {}) refers to a token outside [0, {})", r, m.left, m.right,
                  limit);
  }
  bpe.index();
  TRAJCAT_CHECK(bpe.rank_.size() == bpe.merges_.size(), "bpe: the merges list repeats a pair");
  return bpe;
}

void Bpe::index() {
  rank_.clear();
  rank_.reserve(merges_.size());
  length_.assign(static_cast<size_t>(vocab_size()), 1);
  for (size_t r = 0; r < merges_.size(); ++r) {
    const BpeMerge& m = merges_[r];
    rank_.emplace(pair_key(m.left, m.right), static_cast<int32_t>(r));
    length_[static_cast<size_t>(alphabet_) + r] = std::min(
        kLengthCap, length_[static_cast<size_t>(m.left)] + length_[static_cast<size_t>(m.right)]);
  }
}

int64_t Bpe::token_length(int32_t id) const {
  return id >= 0 && id < vocab_size() ? length_[static_cast<size_t>(id)] : 0;
}

std::vector<int32_t> Bpe::encode(const std::vector<int32_t>& symbols) const {
  const int64_t n = static_cast<int64_t>(symbols.size());
  if (n == 0) return {};
  std::vector<int32_t> sym = symbols;
  std::vector<int32_t> prev(symbols.size()), next(symbols.size());
  for (int64_t i = 0; i < n; ++i) {
    TRAJCAT_CHECK(sym[static_cast<size_t>(i)] >= 0 && sym[static_cast<size_t>(i)] < alphabet_,
                  "bpe: symbol {} is {}, outside the alphabet [0, {})", i,
                  sym[static_cast<size_t>(i)], alphabet_);
    prev[static_cast<size_t>(i)] = static_cast<int32_t>(i - 1);
    next[static_cast<size_t>(i)] = i + 1 < n ? static_cast<int32_t>(i + 1) : -1;
  }
  auto rank_of = [&](int32_t left, int32_t right) {
    auto it = rank_.find(pair_key(left, right));
    return it == rank_.end() ? -1 : it->second;
  };
  using Entry = std::pair<int32_t, int32_t>;  // (rank, left position): lowest rank, leftmost
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
  for (int64_t i = 0; i + 1 < n; ++i) {
    const int32_t r = rank_of(sym[static_cast<size_t>(i)], sym[static_cast<size_t>(i + 1)]);
    if (r >= 0) heap.push({r, static_cast<int32_t>(i)});
  }
  while (!heap.empty()) {
    const auto [r, i] = heap.top();
    heap.pop();
    const size_t ui = static_cast<size_t>(i);
    const int32_t j = next[ui];
    if (sym[ui] < 0 || j < 0) continue;
    const BpeMerge& m = merges_[static_cast<size_t>(r)];
    if (sym[ui] != m.left || sym[static_cast<size_t>(j)] != m.right) continue;
    sym[ui] = alphabet_ + r;
    sym[static_cast<size_t>(j)] = -1;
    const int32_t k = next[static_cast<size_t>(j)];
    next[ui] = k;
    if (k >= 0) prev[static_cast<size_t>(k)] = i;
    const int32_t p = prev[ui];
    if (p >= 0) {
      const int32_t rp = rank_of(sym[static_cast<size_t>(p)], sym[ui]);
      if (rp >= 0) heap.push({rp, p});
    }
    if (k >= 0) {
      const int32_t rk = rank_of(sym[ui], sym[static_cast<size_t>(k)]);
      if (rk >= 0) heap.push({rk, i});
    }
  }
  std::vector<int32_t> out;
  for (int32_t i = 0; i >= 0; i = next[static_cast<size_t>(i)])
    out.push_back(sym[static_cast<size_t>(i)]);
  return out;
}

std::vector<int32_t> Bpe::decode(const std::vector<int32_t>& tokens, int64_t max_symbols,
                                 int64_t* unknown, bool* truncated) const {
  std::vector<int32_t> out;
  std::vector<int32_t> stack;
  int64_t bad = 0;
  bool cut = false;
  for (const int32_t id : tokens) {
    if (id < 0 || id >= vocab_size()) {
      ++bad;
      continue;
    }
    stack.push_back(id);
    while (!stack.empty() && !cut) {
      const int32_t t = stack.back();
      stack.pop_back();
      if (t < alphabet_) {
        if (static_cast<int64_t>(out.size()) >= max_symbols) {
          cut = true;
        } else {
          out.push_back(t);
        }
      } else {
        const BpeMerge& m = merges_[static_cast<size_t>(t - alphabet_)];
        stack.push_back(m.right);
        stack.push_back(m.left);
      }
    }
    if (cut) break;
  }
  if (unknown) *unknown = bad;
  if (truncated) *truncated = cut;
  return out;
}

nlohmann::json Bpe::to_json() const {
  nlohmann::json merges = nlohmann::json::array();
  for (const BpeMerge& m : merges_) merges.push_back({m.left, m.right});
  return {{"alphabet_size", alphabet_}, {"merges", std::move(merges)}};
}

Bpe Bpe::from_json(const nlohmann::json& json) {
  TRAJCAT_CHECK(json.is_object(), "bpe: expected a JSON object");
  TRAJCAT_CHECK(json.contains("alphabet_size") && json.at("alphabet_size").is_number_integer(),
                "bpe: 'alphabet_size' must be an integer");
  TRAJCAT_CHECK(json.contains("merges") && json.at("merges").is_array(),
                "bpe: 'merges' must be an array");
  const int64_t alphabet = json.at("alphabet_size").get<int64_t>();
  TRAJCAT_CHECK(alphabet >= 1 && alphabet < std::numeric_limits<int32_t>::max(),
                "bpe: 'alphabet_size' {} is out of range", alphabet);
  std::vector<BpeMerge> merges;
  const auto& list = json.at("merges");
  merges.reserve(list.size());
  for (size_t r = 0; r < list.size(); ++r) {
    const auto& m = list[r];
    TRAJCAT_CHECK(
        m.is_array() && m.size() == 2 && m[0].is_number_integer() && m[1].is_number_integer(),
        "bpe: 'merges'[{}] must be a pair of integers", r);
    const int64_t left = m[0].get<int64_t>(), right = m[1].get<int64_t>();
    TRAJCAT_CHECK(left >= 0 && right >= 0 && left < std::numeric_limits<int32_t>::max() &&
                      right < std::numeric_limits<int32_t>::max(),
                  "bpe: 'merges'[{}] has an id out of range", r);
    merges.push_back({static_cast<int32_t>(left), static_cast<int32_t>(right)});
  }
  return from_merges(static_cast<int32_t>(alphabet), std::move(merges));
}

}  // namespace trajcat::codec
