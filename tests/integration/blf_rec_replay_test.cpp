// blf_rec replay refuses a recording whose channel on a system topic has no schema, or another
// type's: a clear error (exit 2) before anything goes on the wire (no DDS participant is made).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "mcap/mcap_writer.hpp"
#include "run_command.hpp"

namespace {

using blf::testing::Result;

Result replay(const std::string& file) {
  return blf::testing::run_command(std::string(BLF_REC_BIN) + " replay " + file + " --fast");
}

std::string write(const std::string& name, bool with_schema) {
  const auto path = std::filesystem::temp_directory_path() / ("blf_replay_" + name + ".mcap");
  blf::mcap::McapWriter w;
  w.open(path.string(), "x-blfnav", "test");
  const std::uint16_t schema =
      with_schema ? w.add_schema("blf_msgs::ServiceStatus", "omgidl", std::string_view("x")) : 0;
  const std::uint16_t ch = w.add_channel(schema, "VehicleState", "cdr", {});
  const std::vector<std::uint8_t> payload(16, 0);
  w.write_message(ch, 0, 1, 1, payload);
  w.close();
  return path.string();
}

TEST(BlfRecReplay, ChannelWithoutSchemaIsAClearError) {
  const Result r = replay(write("noschema", false));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("replay: channel 1 (VehicleState) has no schema; expected "
                          "blf_msgs::VehicleState"),
            std::string::npos)
      << r.output;
}

TEST(BlfRecReplay, ChannelWithAnotherTypeIsAClearError) {
  const Result r = replay(write("othertype", true));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("has schema blf_msgs::ServiceStatus; expected blf_msgs::VehicleState"),
            std::string::npos)
      << r.output;
}

}  // namespace
