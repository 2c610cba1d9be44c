// strata — line:column of every value in a JSON text, keyed by JSON pointer.
//
// nlohmann::json keeps no source positions, so semantic errors (wrong type, out of range,
// unknown key) would have nothing to point at. One extra scan of the text fixes that.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <string_view>

namespace strata {

struct JsonPos {
  int line = 1, column = 1;  // 1-based; column counts bytes, as nlohmann's parse errors do
};

class JsonPositions {
 public:
  // Scans JSON text (comments allowed). Stops quietly at the first thing that is not JSON, so it
  // is safe on text nlohmann rejected part way.
  explicit JsonPositions(std::string_view text);

  // Where the value at `pointer` starts; the nearest recorded ancestor if there is none.
  JsonPos value(const std::string& pointer) const;
  // Where the member name of `pointer` starts (for unknown keys); the value for array elements.
  JsonPos key(const std::string& pointer) const;

  // First duplicated member name (nlohmann silently keeps the last one); empty if none.
  const std::string& duplicate() const { return duplicate_; }
  // First number that does not fit a double (nlohmann reports it without a position).
  bool has_overflow() const { return overflow_found_; }
  JsonPos overflow() const { return overflow_; }

  // Bounds on hostile text (each position entry holds its whole pointer, so depth and key length
  // multiply the memory): the scan stops at the first container nested deeper than kMaxDepth or
  // member name longer than kMaxKeyBytes, and `limit()` says which and where; empty if none.
  static constexpr std::size_t kMaxDepth = 64;
  static constexpr std::size_t kMaxKeyBytes = 256;
  const std::string& limit() const { return limit_; }
  JsonPos limit_position() const { return limit_at_; }

 private:
  struct Entry {
    JsonPos key, value;
  };
  const Entry* find(const std::string& pointer) const;
  std::map<std::string, Entry> entries_;
  std::string duplicate_;
  bool overflow_found_ = false;
  JsonPos overflow_;
  std::string limit_;
  JsonPos limit_at_;
};

// JSON pointer (RFC 6901) of a member or element below `base`.
std::string json_pointer_child(const std::string& base, std::string_view key);
std::string json_pointer_child(const std::string& base, std::size_t index);

}  // namespace strata
