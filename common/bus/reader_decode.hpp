#pragma once
// For the fuzzer only (tests/fuzz/reader_cdr_fuzz.cpp, built by tests/fuzz/run_fuzz.sh; not part
// of the main build). The three CDR decoders a sample meets: Fast DDS's generated
// type support and Cyclone DDS's stream normalizer and reader, each as the reader of that vendor
// runs it on a received payload, and the project's own (idl/cdr_reader.hpp, blf_rec's export).
// Each takes a whole payload, encapsulation header first, and gives the blf::msg struct of topic
// `topic` (an index into BLF_FOR_EACH_TOPIC) as its CSV row, or nothing if it refuses the payload.
// The two vendor halves live in the vendor folders (fastdds/, cyclonedds/reader_decode.cpp), as
// every vendor header does; both vendors' generated headers are called blf_msgs.h.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace blf::fuzz {

std::optional<std::string> fastdds_decode(std::size_t topic, std::span<const std::uint8_t> cdr);
std::optional<std::string> cyclone_decode(std::size_t topic, std::span<const std::uint8_t> cdr);

}  // namespace blf::fuzz
