// common/mcap: CRC-32 vectors, writer/reader round trips, chunking, indexes, statistics, CRCs
// checked independently of the reader, corruption and truncation, recovery, foreign files.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "mcap/crc32.hpp"
#include "mcap/mcap_reader.hpp"
#include "mcap/mcap_writer.hpp"
#include "mcap/records.hpp"
#include "mcap/recover.hpp"

namespace blf::mcap {
namespace {

namespace fs = std::filesystem;
constexpr std::uint64_t kMs = 1'000'000;

std::string tmp(const std::string& name) {
  return ::testing::TempDir() + "blf_mcap_" + std::to_string(::getpid()) + "_" + name;
}
Bytes slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(f), {});
}
void dump(const std::string& path, ByteSpan b) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), b.size());
}
std::uint64_t le(const Bytes& b, std::uint64_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(b[at + i]) << (8 * i);
  return v;
}
::testing::AssertionResult has(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << s << "' does not contain '" << part << "'";
}
// The McapError that f throws (fails the test if it throws nothing or anything else).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const McapError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no McapError";
  return "";
}

const std::map<std::string, std::string> kQos = {
    {"reliability", "reliable"}, {"durability", "transient_local"}, {"history", "keep_last:1"}};

// Three schemas, four channels, `n` messages spread over them at 1 ms steps (a few out of order).
struct Recording {
  std::vector<Message> messages;
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
};
Recording write_file(const std::string& path, WriterOptions opt, int n = 600) {
  Recording r;
  McapWriter w(opt);
  w.open(path, "x-blfnav", "blfnav-test");
  const char* idl[] = {"module blf_msgs { struct VehicleState { double t; }; };",
                       "module blf_msgs { struct RotorCommand { double w[4]; }; };",
                       "module blf_msgs { struct ServiceStatus { string name; }; };"};
  const char* names[] = {"blf_msgs::VehicleState", "blf_msgs::RotorCommand",
                         "blf_msgs::ServiceStatus"};
  for (int i = 0; i < 3; ++i) {
    const auto id = w.add_schema(names[i], "omgidl", std::string_view(idl[i]));
    r.schemas.push_back({id, names[i], "omgidl", Bytes(idl[i], idl[i] + std::strlen(idl[i]))});
  }
  const char* topics[] = {"VehicleState", "RotorCommand", "ServiceStatus", "NavigationGoal"};
  const std::uint16_t schema_of[] = {1, 2, 3, 0};
  for (int i = 0; i < 4; ++i) {
    const auto id = w.add_channel(schema_of[i], topics[i], "cdr", kQos);
    r.channels.push_back({id, schema_of[i], topics[i], "cdr", kQos});
  }
  for (int k = 0; k < n; ++k) {
    Message m;
    m.channel_id = static_cast<std::uint16_t>(1 + k % 4);
    m.sequence = static_cast<std::uint32_t>(k);
    m.log_time = 1'000'000'000 + static_cast<std::uint64_t>(k) * kMs - (k % 7 == 3 ? kMs / 2 : 0);
    m.publish_time = m.log_time - 1000;
    m.data.assign(static_cast<std::size_t>(40 + k % 50), static_cast<std::uint8_t>(k));
    w.write_message(m.channel_id, m.sequence, m.log_time, m.publish_time, m.data);
    r.messages.push_back(std::move(m));
  }
  for (int i = 1; i <= 4; ++i)
    EXPECT_EQ(w.message_count(static_cast<std::uint16_t>(i)), static_cast<std::uint64_t>(n / 4));
  w.close();
  return r;
}

TEST(McapCrc32, KnownVectors) {
  auto crc = [](std::string_view s) {
    return crc32(ByteSpan(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()));
  };
  EXPECT_EQ(crc("123456789"), 0xCBF43926u);
  EXPECT_EQ(crc(""), 0u);
  EXPECT_EQ(crc("a"), 0xE8B7BE43u);
  EXPECT_EQ(crc("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
  Crc32 inc;  // incremental, split at odd places
  inc.update("The quick b", 11);
  inc.update("rown fox jumps over the lazy dog", 32);
  EXPECT_EQ(inc.value(), 0x414FA339u);
}

class McapRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(McapRoundTrip, EverythingReadsBackAndEveryIndexAndCrcHolds) {
  const std::string path = tmp("rt_" + GetParam());
  WriterOptions opt;
  opt.compression = GetParam();
  opt.chunk_size = 4096;
  const Recording rec = write_file(path, opt);
  McapReader r(path);
  EXPECT_EQ(r.header().profile, "x-blfnav");
  EXPECT_EQ(r.header().library, "blfnav-test");
  const ScanResult s = r.scan();
  ASSERT_EQ(r.schemas().size(), 3u);
  for (const auto& sc : rec.schemas) EXPECT_EQ(r.schemas().at(sc.id), sc);
  ASSERT_EQ(r.channels().size(), 4u);
  for (const auto& ch : rec.channels) EXPECT_EQ(r.channels().at(ch.id), ch);
  EXPECT_TRUE(r.read_messages() == rec.messages);

  const Statistics& st = *r.statistics();
  EXPECT_EQ(st.message_count, 600u);
  EXPECT_EQ(st.schema_count, 3);
  EXPECT_EQ(st.channel_count, 4u);
  EXPECT_EQ(st.chunk_count, r.chunk_indexes().size());
  EXPECT_GT(st.chunk_count, 5u);
  EXPECT_EQ(st.message_start_time, 1'000'000'000u);
  EXPECT_EQ(st.message_end_time, 1'000'000'000u + 599 * kMs);
  for (std::uint16_t c = 1; c <= 4; ++c) EXPECT_EQ(st.channel_message_counts.at(c), 150u);
  EXPECT_EQ(s.channel_message_counts, st.channel_message_counts);

  // Independently of the reader: the layout and both CRCs as the specification defines them.
  const Bytes b = slurp(path);
  const Footer& f = *r.footer();
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), b.end() - 8));
  const std::uint64_t data_end = f.summary_start - 13;  // Data End: 9 + 4 bytes
  ASSERT_EQ(b[data_end], 0x0F);
  EXPECT_EQ(le(b, data_end + 9, 4), crc32(ByteSpan(b).first(data_end)));
  const std::uint64_t footer = b.size() - 8 - 29;
  ASSERT_EQ(b[footer], 0x02);
  EXPECT_EQ(f.summary_crc,
            crc32(ByteSpan(b).subspan(f.summary_start, footer + 25 - f.summary_start)));
  EXPECT_NE(f.summary_crc, 0u);
  // Summary Offsets: one per group, Schema, Channel, Chunk Index and Statistics.
  ASSERT_EQ(r.summary_offsets().size(), 4u);
  for (const auto& so : r.summary_offsets()) EXPECT_EQ(b[so.group_start], so.group_opcode);
  // Each chunk index points at its chunk and at one Message Index per channel right after it.
  std::uint64_t indexed = 0;
  for (const auto& ci : r.chunk_indexes()) {
    EXPECT_EQ(b[ci.chunk_start_offset], 0x06);
    EXPECT_EQ(ci.compression, GetParam());
    EXPECT_EQ(ci.message_index_offsets.begin()->second, ci.chunk_start_offset + ci.chunk_length);
    for (const auto& [ch, off] : ci.message_index_offsets) {
      EXPECT_EQ(b[off], 0x07);
      EXPECT_EQ(le(b, off + 9, 2), ch);
      indexed += le(b, off + 11, 4) / 16;
    }
    std::uint64_t len = 0;
    for (const auto& [ch, off] : ci.message_index_offsets) len += 9 + le(b, off + 1, 8);
    EXPECT_EQ(len, ci.message_index_length);
    EXPECT_LE(ci.message_end_time - ci.message_start_time, 100 * kMs);
  }
  EXPECT_EQ(indexed, 600u);
  fs::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapRoundTrip, ::testing::Values("", "zstd"),
                         [](const auto& p) { return p.param.empty() ? "none" : p.param; });

TEST(McapWriter, ChunksCloseAtSizeAtTimeSpanAndOnFlush) {
  const std::string path = tmp("bounds");
  {
    WriterOptions opt;
    opt.chunk_size = 1000;
    opt.chunk_span_ns = 0;
    write_file(path, opt, 200);
    McapReader r(path);
    r.scan();
    const auto& cis = r.chunk_indexes();
    for (std::size_t i = 0; i + 1 < cis.size(); ++i) {
      EXPECT_GE(cis[i].uncompressed_size, 1000u);
      EXPECT_LT(cis[i].uncompressed_size, 1000u + 9 + 22 + 90);  // at most one message over
    }
  }
  {
    WriterOptions opt;  // default: 1 MiB or 100 ms of log time
    McapWriter w(opt);
    w.open(path);
    const auto ch = w.add_channel(0, "t", "cdr");
    const Bytes data(10, 1);
    for (int k = 0; k < 1000; ++k)
      w.write_message(ch, 0, static_cast<std::uint64_t>(k) * kMs, 0, data);
    EXPECT_EQ(w.chunk_count(), 9u);  // the 10th is still open
    w.flush();
    EXPECT_EQ(w.chunk_count(), 10u);
    w.flush();  // nothing new: no empty chunk
    EXPECT_EQ(w.chunk_count(), 10u);
    w.close();
    McapReader r(path);
    EXPECT_EQ(r.scan().message_count, 1000u);
    for (std::size_t i = 0; i < r.chunk_indexes().size(); ++i) {
      EXPECT_EQ(r.chunk_indexes()[i].message_start_time, i * 100 * kMs);
      EXPECT_EQ(r.chunk_indexes()[i].message_end_time, i * 100 * kMs + 99 * kMs);
    }
  }
  McapWriter w;
  EXPECT_THROW(w.add_schema("a", "omgidl", std::string_view("x")), std::logic_error);
  w.open(path);
  EXPECT_THROW(w.add_channel(7, "t", "cdr"), std::invalid_argument);
  EXPECT_THROW(w.write_message(1, 0, 0, 0, {}), std::invalid_argument);
  EXPECT_EQ(w.message_count(3), 0u);
  w.close();
  EXPECT_THROW(McapWriter(WriterOptions{"lz4", 3, 1024, 0}), std::invalid_argument);
  McapReader empty(path);  // a file with no message is valid too
  EXPECT_EQ(empty.scan().message_count, 0u);
  fs::remove(path);
}

TEST(McapWriter, MetadataRoundTripsAndIsCountedInTheStatistics) {
  const std::string path = tmp("metadata");
  const Metadata scenario{"scenario", {{"name", "s1"}, {"yaml", "a: 1\nb: [2, 3]\n"}, {"e", ""}}};
  {
    McapWriter w;
    w.open(path);
    w.add_metadata(scenario);
    const auto ch = w.add_channel(0, "t", "cdr");
    w.write_message(ch, 0, 5, 5, Bytes{1, 2});
    w.add_metadata({"second", {}});
    w.close();
  }
  McapReader r(path);
  const ScanResult s = r.scan();
  ASSERT_EQ(s.metadata.size(), 2u);
  EXPECT_EQ(s.metadata[0], scenario);
  EXPECT_EQ(s.metadata[1].name, "second");
  ASSERT_TRUE(r.statistics().has_value());
  EXPECT_EQ(r.statistics()->metadata_count, 2u);  // the summary agrees with the scan
  fs::remove(path);
}

TEST(McapReader, CorruptChunkSummaryOrDataSectionIsACrcError) {
  const std::string path = tmp("corrupt");
  write_file(path, WriterOptions{"", 3, 4096, 0});
  const Bytes good = slurp(path);
  const McapReader r0(path);
  const ChunkIndex ci = r0.chunk_indexes().at(2);
  Bytes bad = good;
  bad[ci.chunk_start_offset + ci.chunk_length - 5] ^= 0x40;  // message data inside chunk 2
  McapReader r1 = McapReader::from_bytes(bad);
  std::string e = error_of([&] { r1.scan(); });
  EXPECT_TRUE(has(e, "Chunk CRC mismatch"));
  EXPECT_TRUE(has(e, "offset " + std::to_string(ci.chunk_start_offset)));

  write_file(path, WriterOptions{});  // zstd: the frame or the CRC catches it
  const Bytes z = slurp(path);
  const ChunkIndex zc = McapReader(path).chunk_indexes().at(0);
  for (std::uint64_t at = zc.chunk_start_offset + 60; at < zc.chunk_start_offset + zc.chunk_length;
       at += 37) {
    Bytes zb = z;
    zb[at] ^= 0x10;
    McapReader rz = McapReader::from_bytes(zb);
    e = error_of([&] { rz.scan(); });
    EXPECT_TRUE(has(e, "offset " + std::to_string(zc.chunk_start_offset)));
  }
  bad = z;
  bad[McapReader(path).footer()->summary_start + 20] ^= 1;
  e = error_of([&] { McapReader::from_bytes(bad); });
  EXPECT_TRUE(has(e, "summary CRC mismatch"));
  bad = z;
  bad[8 + 9 + (4 + 8) + (4 + 11) + 9 + 2 + 4] ^= 1;  // a letter of the first schema's name
  McapReader r2 = McapReader::from_bytes(bad);
  e = error_of([&] { r2.scan(); });
  EXPECT_TRUE(has(e, "data section CRC mismatch"));
  fs::remove(path);
}

TEST(McapReader, TruncatedAtEvery97thByteIsAClearErrorNeverACrash) {
  const std::string path = tmp("trunc");
  const Recording rec = write_file(path, WriterOptions{"zstd", 3, 2048, 0}, 200);
  const Bytes b = slurp(path);
  for (std::size_t cut = 0; cut < b.size(); cut += 97) {
    const ByteSpan part = ByteSpan(b).first(cut);
    const std::string e = error_of([&] { McapReader::from_bytes(part).scan(); });
    EXPECT_TRUE(has(e, "truncated") || has(e, "not an MCAP")) << cut;
    // Reading what is there: the messages before the cut, in order, then a clear error (or none
    // when the cut falls after Data End).
    std::size_t i = 0;
    try {
      McapReader r = McapReader::from_bytes(part, ReaderOptions{true, 1 << 20});
      EXPECT_TRUE(r.scan([&](const Message& m) {
                     ASSERT_LT(i, rec.messages.size());
                     EXPECT_EQ(m.sequence, rec.messages[i++].sequence);
                   }).data_end_found);
    } catch (const McapError& err) {
      EXPECT_TRUE(has(err.what(), "truncated") || has(err.what(), "not an MCAP")) << cut;
    }
  }
  fs::remove(path);
}

TEST(McapReader, ForeignBadAndAbsurdInputsAreClearErrors) {
  const std::string path = tmp("foreign.txt");
  std::ofstream(path) << "time,x,y,z\n0.0,1,2,3\n0.1,1,2,3\n";
  EXPECT_TRUE(has(error_of([&] { McapReader r(path); }), "not an MCAP file"));
  EXPECT_TRUE(has(error_of([&] { recover(path, path + ".out"); }), "not an MCAP file"));
  EXPECT_TRUE(has(error_of([&] { McapReader::from_bytes({}); }), "not an MCAP file"));
  fs::remove(path);

  // Hand-made files: magic, Header, one bad record, Data End and a proper summary.
  auto chunk = [](std::uint64_t size, const char* compression, std::uint64_t records) {
    Bytes b;
    put_chunk_prefix(b, ChunkHeader{0, 0, size, 0, compression, 8});
    Encoder(b).u64(records);
    return b;
  };
  Bytes long_schema, twice;
  Encoder e(long_schema);
  const auto r = e.begin_record(Op::kSchema);
  e.u16(1);
  e.str("s");
  e.str("omgidl");
  e.u32(0xFFFFFFFF);
  e.end_record(r);
  put_schema(twice, Schema{1, "a", "omgidl", {}});
  put_schema(twice, Schema{1, "b", "omgidl", {}});
  Bytes orphan;
  put_message(orphan, 9, 0, 0, 0, {});
  const std::vector<std::pair<Bytes, std::string>> cases = {
      {chunk(8, "lz4", 0), "unsupported compression 'lz4'"},
      {Bytes{0x05, 0, 0, 0, 0, 0, 0, 0, 0x10}, "declares length 1152921504606846976"},
      {chunk(std::uint64_t{1} << 40, "zstd", 0), "above the reader's limit"},
      {chunk(std::uint64_t{1} << 30, "zstd", 0xFD2FB528), "zstd chunk"},  // magic, then zeros
      {long_schema, "field 'data' needs 4294967295 bytes"},
      {orphan, "Channel 9, which is not defined"},
      {twice, "Schema 1 differs from an earlier one"},
  };
  for (const auto& [body, expected] : cases) {
    Bytes b(kMagic.begin(), kMagic.end());
    put_header(b, Header{});
    b.insert(b.end(), body.begin(), body.end());
    const Bytes tail = encode_tail(b.size(), crc32(b), {}, {}, {}, Statistics{});
    b.insert(b.end(), tail.begin(), tail.end());
    EXPECT_TRUE(has(error_of([&] { McapReader::from_bytes(b).scan(); }), expected));
    // recover() stops at the bad record and still writes a valid file.
    dump(path, b);
    const Recovery rv = recover(path, path + ".out");
    EXPECT_FALSE(rv.data_end_found) << rv.stop_reason;
    EXPECT_NO_THROW(McapReader(path + ".out").scan()) << expected;
  }
  fs::remove(path);
  fs::remove(path + ".out");
}

TEST(McapRecover, TruncatedFileKeepsExactlyTheCompleteChunks) {
  const std::string path = tmp("rec"), cut = tmp("rec_cut"), out = tmp("rec_out");
  const Recording rec = write_file(path, WriterOptions{"zstd", 3, 3000, 0});
  const Bytes b = slurp(path);
  const std::vector<ChunkIndex> cis = McapReader(path).chunk_indexes();
  ASSERT_GT(cis.size(), 6u);
  for (std::size_t j : {std::size_t{0}, std::size_t{3}, cis.size() - 1}) {
    for (std::uint64_t at :
         {cis[j].chunk_start_offset + cis[j].chunk_length / 2, cis[j].chunk_start_offset + 3}) {
      dump(cut, ByteSpan(b).first(at));
      EXPECT_TRUE(has(error_of([&] { McapReader r(cut); }), "truncated"));
      const Recovery rv = recover(cut, out);
      McapReader r(out);
      const std::vector<Message> got = r.read_messages();  // the strict reader accepts it
      std::ptrdiff_t n = 0;  // messages in chunks 0..j-1, from their Message Index records
      for (std::size_t k = 0; k < j; ++k)
        for (const auto& [ch, off] : cis[k].message_index_offsets)
          n += static_cast<std::ptrdiff_t>(le(b, off + 11, 4) / 16);
      EXPECT_EQ(rv.chunks_kept, j);
      EXPECT_EQ(r.chunk_indexes().size(), j);
      EXPECT_EQ(rv.messages_kept, static_cast<std::uint64_t>(n));
      EXPECT_TRUE(got == std::vector<Message>(rec.messages.begin(), rec.messages.begin() + n));
      EXPECT_EQ(rv.bytes_dropped, at - cis[j].chunk_start_offset);
      EXPECT_FALSE(rv.data_end_found);
      EXPECT_EQ(r.schemas().size(), 3u);
      EXPECT_EQ(r.channels().size(), 4u);
    }
  }
  const Recovery whole = recover(path, out);  // a complete file comes through unchanged
  EXPECT_TRUE(whole.data_end_found);
  EXPECT_EQ(whole.messages_kept, 600u);
  EXPECT_EQ(slurp(out), b);
  EXPECT_THROW(recover(path, path), std::invalid_argument);  // never overwrites its input
  EXPECT_EQ(slurp(path), b);
  for (const auto& p : {path, cut, out}) fs::remove(p);
}

TEST(McapRecover, AfterSigkillKeepsEverythingFlushed) {
  const std::string path = tmp("killed"), out = tmp("killed_out");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {  // the recorder: 3 flushed batches, then one more buffered, then SIGKILL
    McapWriter w;
    w.open(path);
    const auto ch = w.add_channel(w.add_schema("S", "omgidl", std::string_view("struct S {};")),
                                  "VehicleState", "cdr", kQos);
    const Bytes data(64, 7);
    for (std::uint32_t k = 0; k < 400; ++k) {
      w.write_message(ch, k, k * kMs, k * kMs, data);
      if (k % 100 == 99 && k < 300) w.flush();
    }
    ::raise(SIGKILL);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_TRUE(has(error_of([&] { McapReader r(path); }), "unfinished"));
  const Recovery rv = recover(path, out);
  EXPECT_EQ(rv.messages_kept, 300u);
  McapReader r(out);
  const auto got = r.read_messages();
  ASSERT_EQ(got.size(), 300u);
  for (std::uint32_t k = 0; k < 300; ++k) EXPECT_EQ(got[k].sequence, k);
  EXPECT_EQ(r.statistics()->channel_message_counts.at(1), 300u);
  EXPECT_EQ(r.channels().at(1).metadata, kQos);
  fs::remove(path);
  fs::remove(out);
}

}  // namespace
}  // namespace blf::mcap
