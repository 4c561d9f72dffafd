// services/blf_rec/commands: info, export and recover as functions. Includes the regressions
// found while fuzzing them (tests/fuzz/blf_rec_fuzz.cpp): topics that are paths, one topic with
// two schemas, channels absent from the summary, payloads that do not decode.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "blf_rec/commands.hpp"
#include "mcap/mcap_writer.hpp"
#include "mcap/records.hpp"

namespace blf::rec {
namespace {

namespace fs = std::filesystem;
using mcap::Bytes;

std::string tmp(const std::string& name) {
  return ::testing::TempDir() + "blf_rec_" + std::to_string(::getpid()) + "_" + name;
}
std::string slurp(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}
std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}
std::vector<std::string> files_in(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}
::testing::AssertionResult has(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << s << "' does not contain '" << part << "'";
}
// The rec::Error that f throws (fails the test if it throws nothing or anything else).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no rec::Error";
  return "";
}

// A little-endian plain CDR payload.
struct Cdr {
  Bytes bytes = {0, 1, 0, 0};
  template <class T>
  Cdr& put(T v) {
    while ((bytes.size() - 4) % sizeof(T) != 0) bytes.push_back(0);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
    return *this;
  }
};
// A ThrustTorque: vehicle 7, step k, thrust 1.25, torques -2, 3.5, k.
Bytes thrust_torque(std::uint64_t k) {
  Cdr c;
  c.put(std::uint32_t{7}).put(k).put(0.5).put(std::int64_t{-3}).put(std::uint64_t{9});
  c.put(1.25).put(-2.0).put(3.5).put(static_cast<double>(k));
  return c.bytes;
}
const char* kThrustHeader =
    "log_time_ns,publish_time_ns,vehicle_id,stamp.sim_step,stamp.sim_time_s,"
    "stamp.state_wall_time_ns,stamp.writer_seq,thrust_N,torque_N_m[0],torque_N_m[1],"
    "torque_N_m[2]";

struct Writer {
  mcap::McapWriter w;
  explicit Writer(const std::string& path) { w.open(path, "x-blfnav", "blfnav-test"); }
  std::uint16_t schema(const std::string& name) {
    return w.add_schema(name, "omgidl", std::string_view("module blf_msgs {};"));
  }
};

TEST(BlfRecInfo, CountsRatesAndTheToolsText) {
  const std::string path = tmp("info.mcap");
  {
    Writer w(path);
    const auto s = w.schema("blf_msgs::ThrustTorque");
    const auto a = w.w.add_channel(s, "ThrustTorque", "cdr", {});
    const auto b = w.w.add_channel(0, "Other", "cdr", {});
    for (std::uint64_t k = 0; k <= 10; ++k) w.w.write_message(a, 0, k * 100'000'000, 0, {});
    w.w.write_message(b, 0, 500'000'000, 0, {});
    w.w.close();
  }
  const Summary s = summarize(path);
  EXPECT_EQ(s.message_count, 12u);
  EXPECT_DOUBLE_EQ(s.duration_s, 1.0);
  ASSERT_EQ(s.topics.size(), 2u);
  EXPECT_EQ(s.topics[0].type, "blf_msgs::ThrustTorque");
  EXPECT_EQ(s.topics[1].type, "-");
  EXPECT_DOUBLE_EQ(s.topics[0].rate_hz, 11.0);
  const auto text = lines(format_summary("f.mcap", s));
  ASSERT_EQ(text.size(), 4u);
  EXPECT_EQ(text[0], "f.mcap: 12 messages in 12 chunks, 1.000 s, library 'blfnav-test'");
  EXPECT_EQ(text[2],
            "ThrustTorque             blf_msgs::ThrustTorque                       11       11.0");
  fs::remove(path);
}

TEST(BlfRecExport, OneRowPerMessageInEveryField) {
  const std::string path = tmp("export.mcap"), dir = tmp("export_csv");
  {
    Writer w(path);
    const auto c = w.w.add_channel(w.schema("blf_msgs::ThrustTorque"), "ThrustTorque", "cdr", {});
    w.w.add_channel(w.schema("blf_msgs::VehicleState"), "VehicleState", "cdr", {});  // no messages
    for (std::uint64_t k = 0; k < 3; ++k)
      w.w.write_message(c, 0, 1000 + k, 900 + k, thrust_torque(k));
    w.w.close();
  }
  const ExportResult r = export_to_dir(path, dir, {});
  EXPECT_EQ(r.rows, 3u);
  EXPECT_EQ(r.files, 2u);
  EXPECT_EQ(files_in(dir), (std::vector<std::string>{"ThrustTorque.csv", "VehicleState.csv"}));
  const auto csv = lines(slurp(fs::path(dir) / "ThrustTorque.csv"));
  ASSERT_EQ(csv.size(), 4u);
  EXPECT_EQ(csv[0], kThrustHeader);
  EXPECT_EQ(csv[3], "1002,902,7,2,0.5,-3,9,1.25,-2,3.5,2");
  EXPECT_EQ(lines(slurp(fs::path(dir) / "VehicleState.csv")).size(), 1u);  // its header
  EXPECT_EQ(format_export(dir, r), "exported 3 rows of 2 topics into " + dir + "\n");
  fs::remove_all(dir);
  fs::remove(path);
}

// Before: a topic was joined to the folder as given, so "/robot/state" wrote /robot/state.csv
// (or nothing, silently, when /robot did not exist) and "../x" wrote beside the folder.
TEST(BlfRecExport, TopicsThatArePathsStayInTheFolder) {
  EXPECT_EQ(csv_file_name("VehicleState"), "VehicleState.csv");
  EXPECT_EQ(csv_file_name("/robot/state"), "_robot_state.csv");
  EXPECT_EQ(csv_file_name(".."), "_...csv");
  EXPECT_EQ(csv_file_name(""), "_.csv");
  EXPECT_EQ(csv_file_name(std::string("a\0b", 3)), "a_b.csv");
  EXPECT_EQ(csv_file_name(std::string(300, 'x')).size(), 124u);

  const std::string path = tmp("paths.mcap"), dir = tmp("paths_csv/out");
  {
    Writer w(path);
    const auto s = w.schema("blf_msgs::ThrustTorque");
    for (const char* topic : {"/robot/state", "../escaped", "a/b", ""})
      w.w.write_message(w.w.add_channel(s, topic, "cdr", {}), 0, 1, 1, thrust_torque(1));
    w.w.close();
  }
  EXPECT_EQ(export_to_dir(path, dir, {}).rows, 4u);
  EXPECT_EQ(files_in(dir),
            (std::vector<std::string>{"_.._escaped.csv", "_.csv", "_robot_state.csv", "a_b.csv"}));
  EXPECT_EQ(files_in(tmp("paths_csv")), std::vector<std::string>{"out"});
  fs::remove_all(tmp("paths_csv"));
  fs::remove(path);
}

// Before: two channels of one topic opened the same file twice and overwrote each other's rows.
TEST(BlfRecExport, OneTopicWithTwoSchemasGetsTwoFiles) {
  const std::string path = tmp("two.mcap");
  {
    Writer w(path);
    const auto a = w.w.add_channel(w.schema("blf_msgs::ThrustTorque"), "T", "cdr", {});
    const auto b = w.w.add_channel(w.schema("blf_msgs::ObstacleTruth"), "T", "cdr", {});
    const auto c = w.w.add_channel(w.schema("blf_msgs::ThrustTorque"), "T", "cdr", {});
    Cdr truth;
    truth.put(std::uint32_t{3});
    for (int i = 0; i < 10; ++i) truth.put(0.0);
    w.w.write_message(a, 0, 1, 1, thrust_torque(1));
    w.w.write_message(b, 0, 2, 2, truth.bytes);
    w.w.write_message(c, 0, 3, 3, thrust_torque(3));  // same topic and schema name as a: shared
    w.w.close();
  }
  mcap::McapReader reader(path);
  std::map<std::string, std::ostringstream> out;
  const ExportResult r =
      export_csv(reader, {}, [&](const std::string& name) -> std::ostream& { return out[name]; });
  EXPECT_EQ(r.rows, 3u);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(lines(out["T.csv"].str()).size(), 3u);
  EXPECT_EQ(lines(out["T~2.csv"].str()).size(), 2u);
  EXPECT_TRUE(has(out["T~2.csv"].str(), "obstacle_id"));
  fs::remove(path);
}

// Before: export created its files from the summary's channels only, so a file whose summary
// lists no channels (valid MCAP) exported nothing and said so with "0 rows".
TEST(BlfRecExport, ChannelsOnlyInTheDataSectionAreExported) {
  Bytes f(mcap::kMagic.begin(), mcap::kMagic.end());
  mcap::put_header(f, {"x-blfnav", "hand-made"});
  mcap::put_schema(f, {1, "blf_msgs::ThrustTorque", "omgidl", {}});
  mcap::put_channel(f, {1, 1, "ThrustTorque", "cdr", {}});
  for (std::uint64_t k = 0; k < 2; ++k) mcap::put_message(f, 1, 0, k, k, thrust_torque(k));
  mcap::put_data_end(f, 0);
  f.push_back(static_cast<std::uint8_t>(mcap::Op::kFooter));
  f.push_back(static_cast<std::uint8_t>(mcap::kFooterContent));
  f.insert(f.end(), 7 + mcap::kFooterContent, 0);  // rest of the length, no summary, no CRC
  f.insert(f.end(), mcap::kMagic.begin(), mcap::kMagic.end());

  mcap::McapReader reader = mcap::McapReader::from_bytes(f);
  ASSERT_TRUE(reader.channels().empty());
  std::map<std::string, std::ostringstream> out;
  const ExportResult r =
      export_csv(reader, {}, [&](const std::string& name) -> std::ostream& { return out[name]; });
  EXPECT_EQ(r.rows, 2u);
  EXPECT_EQ(lines(out["ThrustTorque.csv"].str()),
            (std::vector<std::string>{kThrustHeader, "0,0,7,0,0.5,-3,9,1.25,-2,3.5,0",
                                      "1,1,7,1,0.5,-3,9,1.25,-2,3.5,1"}));
}

// Before: a msg::CdrError escaped as "blf_rec: payload too short", naming neither the topic nor
// the message, after writing half a row.
TEST(BlfRecExport, APayloadThatDoesNotDecodeIsAClearError) {
  const std::string path = tmp("short.mcap"), dir = tmp("short_csv");
  {
    Writer w(path);
    const auto c = w.w.add_channel(w.schema("blf_msgs::ThrustTorque"), "ThrustTorque", "cdr", {});
    w.w.write_message(c, 0, 10, 10, thrust_torque(0));
    Bytes cut = thrust_torque(1);
    cut.resize(20);
    w.w.write_message(c, 0, 11, 11, cut);
    w.w.write_message(c, 0, 12, 12, Bytes{1, 0, 0, 0, 0, 0, 0, 0});  // not XCDR1
    w.w.close();
  }
  EXPECT_TRUE(has(error_of([&] { export_to_dir(path, dir, {}); }),
                  "export: ThrustTorque: message 2 (log time 11) does not decode as "
                  "blf_msgs::ThrustTorque: payload too short"));
  EXPECT_EQ(lines(slurp(fs::path(dir) / "ThrustTorque.csv")).size(), 2u);  // no partial row
  ExportOptions only_other;
  only_other.topics = {"Other"};
  EXPECT_EQ(export_to_dir(path, dir, only_other).rows, 0u);
  fs::remove_all(dir);
  fs::remove(path);
}

TEST(BlfRecExport, SkipsWhatItCannotDecodeAndSaysSo) {
  const std::string path = tmp("skip.mcap");
  {
    Writer w(path);
    w.w.add_channel(w.schema("geometry_msgs/Pose"), "pose", "cdr", {});
    w.w.add_channel(w.schema("blf_msgs::ThrustTorque"), "json", "json", {});
    w.w.add_channel(0, "raw", "cdr", {});
    w.w.close();
  }
  std::vector<std::string> warnings;
  ExportOptions o;
  o.warn = [&](const std::string& w) { warnings.push_back(w); };
  mcap::McapReader reader(path);
  std::map<std::string, std::ostringstream> out;
  export_csv(reader, o, [&](const std::string& name) -> std::ostream& { return out[name]; });
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(warnings, (std::vector<std::string>{"pose (no decoder for its schema)",
                                                "json (no decoder for its schema)",
                                                "raw (no decoder for its schema)"}));
  fs::remove(path);
}

TEST(BlfRecExport, AnOutputThatCannotBeWrittenIsAClearError) {
  const std::string path = tmp("out.mcap"), blocker = tmp("blocker");
  {
    Writer w(path);
    w.w.add_channel(w.schema("blf_msgs::ThrustTorque"), "ThrustTorque", "cdr", {});
    w.w.close();
  }
  std::ofstream(blocker) << "a file";
  EXPECT_TRUE(has(error_of([&] { export_to_dir(path, blocker + "/csv", {}); }),
                  "export: cannot create the folder"));
  fs::remove(blocker);
  fs::remove(path);
}

TEST(BlfRecRecover, IntoItselfIsAClearError) {
  const std::string path = tmp("self.mcap");
  {
    Writer w(path);
    w.w.close();
  }
  EXPECT_TRUE(has(error_of([&] { recover_file(path, path); }), "is the input file"));
  const std::string out = tmp("self_out.mcap");
  EXPECT_EQ(recover_file(path, out).messages_kept, 0u);
  EXPECT_EQ(summarize(out).message_count, 0u);
  fs::remove(out);
  fs::remove(path);
}

}  // namespace
}  // namespace blf::rec
