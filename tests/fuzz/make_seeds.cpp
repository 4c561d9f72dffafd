// Writes the seed corpus of the MCAP and blf_rec fuzzers: small files from our writer (zstd and
// uncompressed, several chunks, schemas and channels with QoS metadata, an empty one, a truncated
// one), and recordings like the recorder's: every topic with an omgidl schema and CDR payloads
// that decode (both byte orders), plus the odd cases export must handle (a payload too short,
// topics that are not file names, one topic with two schemas, foreign encodings, no schema, no
// summary).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "mcap/mcap_writer.hpp"
#include "mcap/records.hpp"
#include "messages.hpp"

namespace {

void write(const std::string& path, const std::string& compression, int messages) {
  blf::mcap::WriterOptions o;
  o.compression = compression;
  o.chunk_size = 600;
  blf::mcap::McapWriter w(o);
  w.open(path, "x-blfnav", "blfnav-seed");
  const auto s =
      w.add_schema("blf_msgs::VehicleState", "omgidl",
                   std::string_view("module blf_msgs { struct VehicleState { double t; }; };"));
  const auto a = w.add_channel(s, "VehicleState", "cdr", {{"reliability", "best_effort"}});
  const auto b = w.add_channel(0, "ServiceStatus", "cdr", {{"durability", "transient_local"}});
  std::vector<std::uint8_t> data = {0, 1, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8};
  for (int k = 0; k < messages; ++k) {
    const auto t = static_cast<std::uint64_t>(k) * 1'000'000;
    w.write_message(k % 3 == 0 ? b : a, static_cast<std::uint32_t>(k), t, t, data);
  }
  w.close();
}

// Export reads the schema's name, not its text: a short stand-in keeps the seeds below the
// fuzzer's input size limit (the recorder stores the whole IDL, 5 kB per schema).
constexpr const char* kIdl = "module blf_msgs { /* blf_msgs.idl */ };";

// A CDR payload of `size` bytes after the encapsulation header: every blf::msg type is made of
// fixed-size primitives, so sizeof(Type) bytes of anything decode as it.
std::vector<std::uint8_t> payload(std::size_t size, bool big_endian, std::uint8_t seed) {
  std::vector<std::uint8_t> p = {0, static_cast<std::uint8_t>(big_endian ? 0 : 1), 0, 0};
  for (std::size_t k = 0; k < size; ++k) p.push_back(static_cast<std::uint8_t>(seed + 37 * k));
  return p;
}

void write_typed(const std::string& path, const std::string& compression, bool big_endian,
                 int per_topic) {
  blf::mcap::WriterOptions o;
  o.compression = compression;
  o.chunk_size = 2000;
  blf::mcap::McapWriter w(o);
  w.open(path, "x-blfnav", "blfnav-seed");
  std::uint64_t t = 0;
#define BLF_SEED(Type, Topic)                                                                     \
  {                                                                                               \
    const auto s = w.add_schema(std::string(blf::msg::kIdlModule) + "::" #Type, "omgidl",         \
                                std::string_view(kIdl));                                          \
    const auto c = w.add_channel(s, Topic, "cdr", {{"reliability", "reliable"}});                 \
    for (int k = 0; k < per_topic; ++k, t += 1'000'000)                                           \
      w.write_message(c, static_cast<std::uint32_t>(k), t, t,                                     \
                      payload(sizeof(blf::msg::Type), big_endian, static_cast<std::uint8_t>(k))); \
  }
  BLF_FOR_EACH_TOPIC(BLF_SEED)
#undef BLF_SEED
  w.close();
}

void write_odd(const std::string& path) {
  blf::mcap::McapWriter w;
  w.open(path, "x-blfnav", "blfnav-seed");
  const std::string_view idl(kIdl);
  const auto state = w.add_schema("blf_msgs::VehicleState", "omgidl", idl);
  const auto status = w.add_schema("blf_msgs::ServiceStatus", "omgidl", idl);
  const auto foreign = w.add_schema("geometry_msgs/Pose", "ros2msg", std::string_view("float64 x"));
  const std::uint16_t channels[] = {
      w.add_channel(state, "/robot/state", "cdr", {}),
      w.add_channel(status, "/robot/state", "cdr", {}),  // one topic, two schemas
      w.add_channel(state, "..", "cdr", {}),
      w.add_channel(state, "", "cdr", {}),
      w.add_channel(foreign, "pose", "cdr", {}),
      w.add_channel(state, "json_state", "json", {}),
      w.add_channel(0, "raw", "cdr", {}),
  };
  const auto state_bytes = payload(sizeof(blf::msg::VehicleState), false, 1);
  std::uint64_t t = 0;
  for (const auto c : channels) {
    w.write_message(c, 0, t, t, state_bytes);
    t += 1000;
  }
  w.write_message(channels[0], 1, t, t, payload(9, false, 2));  // too short: export fails
  w.close();
}

// A valid file our writer never makes: no summary (channels known from the data section only)
// and messages outside chunks.
void write_unsummarized(const std::string& path) {
  namespace m = blf::mcap;
  m::Bytes f(m::kMagic.begin(), m::kMagic.end());
  m::put_header(f, {"x-blfnav", "blfnav-seed"});
  m::put_schema(f, {1, "blf_msgs::RotorCommand", "omgidl", {}});
  m::put_channel(f, {1, 1, "RotorCommand", "cdr", {}});
  m::put_schema(f, {2, "blf_msgs::ObstacleTrack", "omgidl", {}});
  m::put_channel(f, {2, 2, "ObstacleTrack", "cdr", {}});
  for (std::uint64_t k = 0; k < 4; ++k) {
    m::put_message(f, 1, 0, k, k, payload(sizeof(blf::msg::RotorCommand), false, 3));
    m::put_message(f, 2, 0, k, k, payload(sizeof(blf::msg::ObstacleTrack), true, 4));
  }
  m::put_data_end(f, 0);
  f.push_back(static_cast<std::uint8_t>(m::Op::kFooter));  // length 20, no summary, no CRC
  f.push_back(static_cast<std::uint8_t>(m::kFooterContent));
  f.insert(f.end(), 7 + m::kFooterContent, 0);
  f.insert(f.end(), m::kMagic.begin(), m::kMagic.end());
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(f.data()), static_cast<std::streamsize>(f.size()));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s SEED_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  std::filesystem::create_directories(dir);
  write(dir + "/zstd.mcap", "zstd", 60);
  write(dir + "/none.mcap", "", 40);
  write(dir + "/empty.mcap", "zstd", 0);
  write_typed(dir + "/typed.mcap", "zstd", false, 3);
  write_typed(dir + "/typed_be.mcap", "", true, 2);
  write_odd(dir + "/odd.mcap");
  write_unsummarized(dir + "/unsummarized.mcap");
  // A killed recording: the zstd file cut inside its data section.
  std::ifstream in(dir + "/zstd.mcap", std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(dir + "/truncated.mcap", std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size() * 2 / 3));
  return 0;
}
