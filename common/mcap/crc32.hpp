#pragma once
// CRC-32 as MCAP uses it (IEEE 802.3: reflected, polynomial 0xEDB88320, initial value and final
// XOR 0xFFFFFFFF), table-driven. "123456789" gives 0xCBF43926.
#include <cstddef>
#include <cstdint>
#include <span>

namespace blf::mcap {

// Incremental form: Crc32 c; c.update(a); c.update(b); c.value() == crc32(a ++ b).
class Crc32 {
 public:
  void update(std::span<const std::uint8_t> bytes);
  void update(const void* data, std::size_t size) {
    update(std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(data), size));
  }
  std::uint32_t value() const { return ~state_; }

 private:
  std::uint32_t state_ = 0xFFFFFFFFu;
};

std::uint32_t crc32(std::span<const std::uint8_t> bytes);

}  // namespace blf::mcap
