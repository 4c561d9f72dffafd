// libFuzzer target for the CDR decoding of every topic at a reader (docs/faults.md, "Validated
// inputs"). The first byte picks the topic; the rest is the payload as it would arrive, with its
// encapsulation header. Each input goes through all three decoders of common/bus/reader_decode.hpp
// and the reader's validation (common/node/input_check.hpp). Never a crash, a sanitizer report, a
// leak or a hang, and:
//  - a payload both vendors decode reads the same on both (a mixed flight sees one value);
//  - a payload Cyclone decodes, the project's own decoder (blf_rec export) reads the same;
//  - a sample of a topic some node reads (idl/blf_msgs.idl) that the validation accepts has no
//    NaN or infinity in it. (ControllerDiagnostics and BarrierClearance go to tools only.)
// Built and run by tests/fuzz/run_fuzz.sh reader_cdr (clang, -fsanitize=fuzzer,address,undefined).
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "bus/reader_decode.hpp"
#include "bus/topics.hpp"
#include "cdr_codec.hpp"
#include "node/input_check.hpp"
#include "node/topology.hpp"

namespace {

[[noreturn]] void fail(const char* topic, const char* why, const std::string& a,
                       const std::string& b) {
  std::fprintf(stderr, "reader_cdr_fuzz: %s: %s\n  %s\n  %s\n", topic, why, a.c_str(), b.c_str());
  std::abort();
}

bool finite_row(const std::string& row) {
  return row.find("nan") == std::string::npos && row.find("inf") == std::string::npos;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t topic = data[0] % blf::bus::kTopicCount;
  const std::span<const std::uint8_t> cdr(data + 1, size - 1);
  const auto id = static_cast<blf::bus::TopicId>(topic);
  const char* name = blf::bus::topic_name(id);
  const auto fast = blf::fuzz::fastdds_decode(topic, cdr);
  const auto cyc = blf::fuzz::cyclone_decode(topic, cdr);
  if (fast && cyc && *fast != *cyc)
    fail(name, "Fast DDS and Cyclone DDS decode differently", *fast, *cyc);
  blf::bus::with_topic_type(id, [&](const auto* type) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(type)>>;
    T m{};
    std::optional<std::string> ours;
    try {
      blf::msg::CdrReader r(cdr);
      blf::msg::decode(r, m);
      std::ostringstream row;
      blf::msg::csv_row(m, row);
      ours = row.str();
    } catch (const blf::msg::CdrError&) {
    }
    if (cyc && ours != cyc)
      fail(name, "Cyclone takes it, blf_rec reads it otherwise", *cyc, ours.value_or("refused"));
    const auto* decl = blf::Topology::standard().topic(name);
    if (decl == nullptr || decl->readers.empty()) return;
    if constexpr (requires { blf::node::check_content(m, blf::node::InputLimits{}); }) {
      if (ours &&
          blf::node::check_content(m, blf::node::InputLimits{}) == blf::node::Rejection::kNone &&
          !finite_row(*ours))
        fail(name, "accepted with a NaN or an infinity", *ours, "");
    }
  });
  return 0;
}
