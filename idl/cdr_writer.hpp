#pragma once
// Writes XCDR1 (plain CDR, little endian) primitives, for the generated encoders in
// cdr_codec.hpp: the mirror of cdr_reader.hpp, with the same alignment rule. The bus never uses
// it (each vendor serializes its own samples); tools and tests do, e.g. blf_rogue's bit flips.
#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

namespace blf::msg {

class CdrWriter {
  static_assert(std::endian::native == std::endian::little, "CdrWriter writes CDR_LE as it is");

 public:
  CdrWriter() : b_{0x00, 0x01, 0x00, 0x00} {}  // the encapsulation header: CDR_LE

  template <class T>
  void write(const T& v) {
    static_assert(std::is_arithmetic_v<T>);
    const std::size_t size = sizeof(T);
    const std::size_t rel = b_.size() - 4;
    b_.resize(b_.size() + (size - rel % size) % size, 0);  // align to the primitive's size
    if constexpr (std::is_same_v<T, bool>) {
      b_.push_back(v ? 1 : 0);
    } else {
      const std::size_t at = b_.size();
      b_.resize(at + size);
      std::memcpy(b_.data() + at, &v, size);  // the project runs on little-endian hosts
    }
  }

  // A CDR string: its length with the terminating NUL (u32), the bytes, the NUL.
  void write_string(const std::string& v) {
    write(static_cast<std::uint32_t>(v.size() + 1));
    b_.insert(b_.end(), v.begin(), v.end());
    b_.push_back(0);
  }

  const std::vector<std::uint8_t>& bytes() const { return b_; }

 private:
  std::vector<std::uint8_t> b_;
};

}  // namespace blf::msg
