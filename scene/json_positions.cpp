#include "json_positions.hpp"

#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <vector>

namespace strata {

std::string json_pointer_child(const std::string& base, std::string_view key) {
  std::string out = base + '/';
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

std::string json_pointer_child(const std::string& base, std::size_t index) {
  return base + '/' + std::to_string(index);
}

namespace {

void append_utf8(std::string& out, uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

// True if the number token is too large for a double (underflow to 0 is fine, as in nlohmann).
bool overflows(std::string_view tok) {
  double d = 0;
  auto r = std::from_chars(tok.data(), tok.data() + tok.size(), d);
  if (r.ec != std::errc::result_out_of_range) return false;
  long double ld = 0;
  auto rl = std::from_chars(tok.data(), tok.data() + tok.size(), ld);
  if (rl.ec == std::errc()) return std::fabs(ld) > static_cast<long double>(DBL_MAX);
  auto e = tok.find_first_of("eE");
  return e == std::string_view::npos || e + 1 >= tok.size() || tok[e + 1] != '-';
}

}  // namespace

JsonPositions::JsonPositions(std::string_view s) {
  std::size_t i = 0;
  JsonPos at;
  const std::size_t n = s.size();
  auto adv = [&] {
    if (s[i] == '\n') {
      ++at.line;
      at.column = 1;
    } else {
      ++at.column;
    }
    ++i;
  };
  auto skip_ws = [&] {
    while (i < n) {
      char c = s[i];
      if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
        adv();
      } else if (c == '/' && i + 1 < n && s[i + 1] == '/') {
        while (i < n && s[i] != '\n') adv();
      } else if (c == '/' && i + 1 < n && s[i + 1] == '*') {
        adv();
        adv();
        while (i < n && !(s[i] == '*' && i + 1 < n && s[i + 1] == '/')) adv();
        if (i < n) {
          adv();
          adv();
        }
      } else {
        break;
      }
    }
  };
  auto hex4 = [&](uint32_t& cp) {
    cp = 0;
    for (int k = 0; k < 4; ++k) {
      if (i >= n) return false;
      char c = s[i];
      uint32_t d;
      if (c >= '0' && c <= '9') d = static_cast<uint32_t>(c - '0');
      else if (c >= 'a' && c <= 'f') d = static_cast<uint32_t>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') d = static_cast<uint32_t>(c - 'A' + 10);
      else return false;
      cp = cp * 16 + d;
      adv();
    }
    return true;
  };
  auto read_string = [&](std::string& out) {  // at the opening quote; decodes escapes
    adv();
    while (i < n && s[i] != '"') {
      if (s[i] != '\\') {
        out += s[i];
        adv();
        continue;
      }
      adv();
      if (i >= n) return false;
      char e = s[i];
      adv();
      switch (e) {
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          uint32_t cp;
          if (!hex4(cp)) return false;
          if (cp >= 0xD800 && cp < 0xDC00 && i + 1 < n && s[i] == '\\' && s[i + 1] == 'u') {
            adv();
            adv();
            uint32_t lo;
            if (!hex4(lo)) return false;
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          append_utf8(out, cp);
          break;
        }
        default: out += e;
      }
    }
    if (i >= n) return false;
    adv();
    return true;
  };

  struct Frame {
    bool object;
    std::string pointer;
    std::size_t count = 0;
  };
  std::vector<Frame> stack;  // explicit stack: deep nesting must not overflow the C++ stack
  std::string ptr;
  JsonPos key_at;
  auto read_key = [&](const Frame& f) {
    skip_ws();
    if (i >= n || s[i] != '"') return false;
    key_at = at;
    std::string name;
    if (!read_string(name)) return false;
    if (name.size() > kMaxKeyBytes) {
      limit_ = "a member name of " + std::to_string(name.size()) + " bytes is longer than the limit of " +
               std::to_string(kMaxKeyBytes);
      limit_at_ = key_at;
      return false;
    }
    ptr = json_pointer_child(f.pointer, name);
    if (duplicate_.empty() && entries_.count(ptr)) duplicate_ = ptr;
    skip_ws();
    if (i >= n || s[i] != ':') return false;
    adv();
    return true;
  };
  auto next_value = [&] {  // after a value: close containers until a ',' leads to the next one
    for (;;) {
      skip_ws();
      if (stack.empty() || i >= n) return false;
      Frame& f = stack.back();
      if (s[i] == ',') {
        adv();
        ++f.count;
        if (f.object) return read_key(f);
        ptr = json_pointer_child(f.pointer, f.count);
        return true;
      }
      if (s[i] != (f.object ? '}' : ']')) return false;
      adv();
      stack.pop_back();
    }
  };

  for (;;) {
    skip_ws();
    if (i >= n) return;
    bool member = !stack.empty() && stack.back().object;
    entries_[ptr] = Entry{member ? key_at : at, at};
    char c = s[i];
    if (c == '{' || c == '[') {
      if (stack.size() == kMaxDepth) {
        limit_ = "containers are nested deeper than the limit of " + std::to_string(kMaxDepth) + " levels";
        limit_at_ = at;
        return;
      }
      adv();
      stack.push_back(Frame{c == '{', ptr});
      skip_ws();
      if (i < n && s[i] == (c == '{' ? '}' : ']')) {
        adv();
        stack.pop_back();
      } else if (c == '{') {
        if (!read_key(stack.back())) return;
        continue;
      } else {
        ptr = json_pointer_child(stack.back().pointer, std::size_t{0});
        continue;
      }
    } else if (c == '"') {
      std::string ignored;
      if (!read_string(ignored)) return;
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      JsonPos start = at;
      std::size_t b = i;
      while (i < n && (s[i] == '-' || s[i] == '+' || s[i] == '.' || s[i] == 'e' || s[i] == 'E' ||
                       (s[i] >= '0' && s[i] <= '9')))
        adv();
      if (!overflow_found_ && overflows(s.substr(b, i - b))) {
        overflow_found_ = true;
        overflow_ = start;
      }
    } else if (c >= 'a' && c <= 'z') {
      while (i < n && s[i] >= 'a' && s[i] <= 'z') adv();
    } else {
      return;
    }
    if (!next_value()) return;
  }
}

const JsonPositions::Entry* JsonPositions::find(const std::string& pointer) const {
  std::string p = pointer;
  for (;;) {
    auto it = entries_.find(p);
    if (it != entries_.end()) return &it->second;
    if (p.empty()) return nullptr;
    p.erase(p.rfind('/'));
  }
}

JsonPos JsonPositions::value(const std::string& pointer) const {
  const Entry* e = find(pointer);
  return e ? e->value : JsonPos{};
}

JsonPos JsonPositions::key(const std::string& pointer) const {
  const Entry* e = find(pointer);
  return e ? e->key : JsonPos{};
}

}  // namespace strata
