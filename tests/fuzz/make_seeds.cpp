// Writes the seed corpus of the MCAP fuzzer: small files from our writer (zstd and uncompressed,
// several chunks, schemas and channels with QoS metadata, an empty one, a truncated one).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "mcap/mcap_writer.hpp"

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
  // A killed recording: the zstd file cut inside its data section.
  std::ifstream in(dir + "/zstd.mcap", std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(dir + "/truncated.mcap", std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size() * 2 / 3));
  return 0;
}
