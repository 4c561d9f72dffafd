#pragma once
// Reads XCDR1 (plain CDR) primitives from a recorded payload, for the generated decoders in
// cdr_codec.hpp. Alignment is relative to the end of the 4-byte encapsulation header; both byte
// orders are accepted. Every read is bounds-checked: a short or foreign payload is a CdrError.
#include <bit>
#include <cstdint>
#include <cstring>
#include <ostream>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace blf::msg {

class CdrError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class CdrReader {
 public:
  explicit CdrReader(std::span<const std::uint8_t> payload) : p_(payload) {
    if (p_.size() < 4) throw CdrError("payload shorter than its encapsulation header");
    if (p_[0] != 0x00 || (p_[1] != 0x00 && p_[1] != 0x01)) {
      throw CdrError("not a plain CDR (XCDR1) payload: encapsulation " + std::to_string(p_[0]) +
                     " " + std::to_string(p_[1]));
    }
    little_ = p_[1] == 0x01;
    pos_ = 4;
  }

  template <class T>
  void read(T& v) {
    static_assert(std::is_arithmetic_v<T>);
    const std::size_t size = sizeof(T);
    const std::size_t rel = pos_ - 4;
    pos_ += (size - rel % size) % size;  // align to the primitive's size
    if (pos_ + size > p_.size()) throw CdrError("payload too short");
    std::uint8_t b[sizeof(T)];
    std::memcpy(b, p_.data() + pos_, size);
    if (little_ != (std::endian::native == std::endian::little)) {
      for (std::size_t i = 0; i < size / 2; ++i) std::swap(b[i], b[size - 1 - i]);
    }
    if constexpr (std::is_same_v<T, bool>) {
      v = b[0] != 0;
    } else {
      std::memcpy(&v, b, size);
    }
    pos_ += size;
  }

  std::size_t consumed() const { return pos_; }

 private:
  std::span<const std::uint8_t> p_;
  bool little_ = true;
  std::size_t pos_ = 0;
};

// Full precision: 17 significant digits round-trip every double.
template <class T>
void csv_value(std::ostream& o, const T& v) {
  if constexpr (std::is_same_v<T, std::uint8_t> || std::is_same_v<T, bool>) {
    o << ',' << static_cast<unsigned>(v);
  } else {
    o << ',' << v;
  }
}

}  // namespace blf::msg
