#pragma once
// The vendor-neutral publish/subscribe seam. Services see only this header and the plain message
// structs (blf::msg, generated from idl/blf_msgs.idl). Fast DDS and Cyclone DDS live behind it,
// in fastdds/ and cyclonedds/; nothing else includes a vendor header.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "bus/qos.hpp"
#include "bus/topics.hpp"
#include "messages.hpp"

namespace blf::bus {

enum class Vendor : std::uint8_t { kFastDds = 0, kCycloneDds = 1 };

// "fastdds" or "cyclonedds"; nullopt otherwise.
std::optional<Vendor> parse_vendor(std::string_view name);
const char* vendor_name(Vendor v);
// The default vendor: $BLF_DDS_VENDOR if set (and valid), else Fast DDS.
Vendor default_vendor();

// Thrown when a participant cannot be created safely (e.g. the loopback profile did not load).
class BusError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Middleware status events, reported to the service instead of being ignored.
enum class EventKind {
  kDeadlineMissed,         // a reader did not receive a sample within the deadline
  kOfferedDeadlineMissed,  // a writer did not write within the deadline
  kIncompatibleQos,        // a matching endpoint was refused for a QoS policy
  kLivelinessChanged,      // a matched writer became alive or not alive
  kLivelinessLost,         // this writer failed its liveliness
  kSampleLost,
  kSampleRejected,
  kMatched,          // an endpoint matched or unmatched (informational)
  kTypeMismatch,     // a remote endpoint uses one of our topic names with another type name
  kSecurityRefused,  // DDS-Security refused a remote participant (authentication or access)
};
const char* event_name(EventKind k);

struct Event {
  EventKind kind;
  std::string topic;
  // e.g. the QoS policy, "alive 1 not_alive 0", or "remote writer type blf_msgs::ObstacleTruth,
  // local type blf_msgs::VehicleState"
  std::string detail;
  std::int64_t total = 0;  // the vendor's running total for this status (type mismatches: ours)
  // kMatched on a reader: the writers matched now, and the GUID of the one that came (empty when
  // one left or the vendor could not tell).
  int matched_now = -1;
  std::string remote_writer_guid;
};
// A GUID as text: the 12-byte prefix and the 4-byte entity id in hex, "prefix.entity".
std::string guid_text(const std::uint8_t (&bytes)[16]);
// Called from middleware threads: must be thread-safe and must not block.
using EventHandler = std::function<void(const Event&)>;

// Type-erased endpoints; `msg` points to the blf::msg struct of the endpoint's topic.
class RawWriter {
 public:
  virtual ~RawWriter() = default;
  virtual void write(const void* msg) = 0;
  virtual int matched_readers() const = 0;
  // As RawCdrWriter::wait_acknowledged.
  virtual bool wait_acknowledged(std::chrono::nanoseconds timeout) = 0;
};

class RawReader {
 public:
  virtual ~RawReader() = default;
  // Takes the oldest unread sample, if any.
  virtual bool take(void* msg) = 0;
  // Blocks until a sample is available or the timeout passes; true if one is available.
  virtual bool wait(std::chrono::nanoseconds timeout) = 0;
  virtual int matched_writers() const = 0;
};

// A reader that needs only every `stride`-th plant step of a topic written every step (in
// lockstep, position_control reads the 1 kHz VehicleState at 200 Hz): only samples with
// stamp.sim_step % stride == phase reach it, so it does not wake for the others
// (docs/dds.md, "Step filters"). Either vendor's reader filters on its receive path, before the
// sample enters its cache. Only for topics with a stamp; stride 1 is no filter.
struct StepFilter {
  std::uint64_t stride = 1;
  std::uint64_t phase = 0;  // < stride
  bool active() const { return stride > 1; }
};
// Throws BusError naming `topic` unless stride >= 1 and phase < stride (both backends call it).
inline void check_step_filter(const StepFilter& f, const std::string& topic) {
  if (f.stride == 0 || f.phase >= f.stride)
    throw BusError("step filter on " + topic + ": phase " + std::to_string(f.phase) +
                   " must be below the stride " + std::to_string(f.stride) + " (and stride >= 1)");
}

// DDS-Security (docs/security.md): the files of one enclave of a keystore made by
// deploy/keystore.sh, as absolute paths. Both vendors use the builtin PKI-DH authentication,
// access control from the signed governance and permissions, and AES-GCM-GMAC.
struct SecurityEnclave {
  std::string dir;                                      // KEYSTORE/enclaves/<name>
  std::string identity_ca, certificate, private_key;    // authentication
  std::string permissions_ca, governance, permissions;  // access control (signed .p7s)
};
// The enclave in folder `dir`; throws BusError naming the first file missing or unreadable.
SecurityEnclave load_enclave(const std::string& dir);
// The environment variable that names a service's enclave folder; the launcher sets it.
inline constexpr const char* kEnclaveVar = "BLF_SECURITY_ENCLAVE";
// $BLF_SHARED_MEMORY=1: the launcher's shared-memory transport (docs/dds.md, "Shared memory").
bool shared_memory_requested();

struct ParticipantOptions {
  int domain_id = 0;
  std::string name;  // participant name, e.g. the service name
  // Secure when set. make_participant fills it from $BLF_SECURITY_ENCLAVE when that is set.
  std::optional<SecurityEnclave> security;
};

// A participant reports kTypeMismatch once per remote endpoint (and local type) that uses a
// topic name this participant has had an endpoint on with a different type name; such endpoints
// never match, so no sample crosses.
// A sample as it crossed the wire, for recording and replay: the serialized payload exactly as
// received, starting with its 4-byte encapsulation header (XCDR1 little endian: 00 01 00 00).
struct CdrSample {
  std::vector<std::uint8_t> bytes;
  std::int64_t source_time_ns = 0;     // the writer's source timestamp (CLOCK_REALTIME) [ns]
  std::int64_t reception_time_ns = 0;  // CLOCK_REALTIME when taken by this reader [ns]
  std::uint8_t writer_guid[16] = {};   // the DataWriter that wrote it (guid_text for display)
};

// Recording: takes samples as raw CDR, and also decodes them into the topic's blf::msg struct
// (so a recorder can check per-writer sequence numbers without a second subscription).
class RawCdrReader {
 public:
  virtual ~RawCdrReader() = default;
  // Takes the oldest unread sample; `msg`, if not null, receives the decoded struct.
  virtual bool take(CdrSample& sample, void* msg) = 0;
  virtual bool wait(std::chrono::nanoseconds timeout) = 0;
  virtual int matched_writers() const = 0;
};

// Replay: publishes recorded CDR payloads unchanged on the topic.
class RawCdrWriter {
 public:
  virtual ~RawCdrWriter() = default;
  // Throws BusError if the payload does not deserialize as the topic's type.
  virtual void write(std::span<const std::uint8_t> cdr) = 0;
  virtual int matched_readers() const = 0;
  // Blocks until every matched reliable reader has acknowledged all samples written, or the
  // timeout passes (false). A replay ends with it: a writer deleted right after its last sample
  // may not have delivered it.
  virtual bool wait_acknowledged(std::chrono::nanoseconds timeout) = 0;
};

// Another system's types on the bus: ROS 2's, for the mirror (docs/ros2.md). Raw CDR only, no
// keys, under the type names a ROS 2 middleware uses. The set is fixed because the Cyclone DDS
// backend needs each type's descriptor (idl/ros2_msgs.idl); the payloads are the caller's.
enum class ForeignType : std::uint8_t { kRos2Odometry, kRos2PoseStamped, kRos2MarkerArray };
// "nav_msgs::msg::dds_::Odometry_", ...
const char* foreign_type_name(ForeignType t);

// A writer of another participant, as its discovery data announced it.
struct RemoteWriter {
  std::string topic, type;
  bool keyed = false;  // from its GUID's entity kind (0x02 with key, 0x03 without)
  bool reliable = false, transient_local = false;
  std::string user_data;  // its USER_DATA QoS as text (ROS 2 Jazzy: "typehash=RIHS01_...;")
};

class Participant {
 public:
  virtual ~Participant() = default;
  virtual Vendor vendor() const = 0;
  // `topic_name` is a test and diagnostic hook: empty (always, in services) means the topic's own
  // name; otherwise the endpoint carries `topic`'s type under that name, e.g. to provoke a type
  // mismatch. Fast DDS holds one type per topic name and participant, so there a name already
  // used with another type throws BusError.
  virtual std::unique_ptr<RawWriter> make_writer(TopicId topic, const QosProfile& qos,
                                                 std::string_view topic_name = {}) = 0;
  // Throws BusError for an active `filter` on a topic without a stamp.
  virtual std::unique_ptr<RawReader> make_reader(TopicId topic, const QosProfile& qos,
                                                 std::string_view topic_name = {},
                                                 StepFilter filter = {}) = 0;
  virtual std::unique_ptr<RawCdrReader> make_cdr_reader(TopicId topic, const QosProfile& qos) = 0;
  virtual std::unique_ptr<RawCdrWriter> make_cdr_writer(TopicId topic, const QosProfile& qos) = 0;
  // Endpoints of a ForeignType on topic `name` (e.g. "rt/blf/odom"). A reader's take() gets no
  // decoded struct (pass nullptr).
  virtual std::unique_ptr<RawCdrWriter> make_foreign_writer(ForeignType type,
                                                            const std::string& name,
                                                            const QosProfile& qos) = 0;
  virtual std::unique_ptr<RawCdrReader> make_foreign_reader(ForeignType type,
                                                            const std::string& name,
                                                            const QosProfile& qos) = 0;
  // The writers of other participants discovered so far and still there.
  virtual std::vector<RemoteWriter> remote_writers() const = 0;
};

// Creates a participant of the given vendor pinned to loopback by its shipped configuration
// (deploy/dds/). Throws BusError if that configuration is missing or did not take effect, or if
// the security files (options.security, else $BLF_SECURITY_ENCLAVE) are missing or refused.
std::unique_ptr<Participant> make_participant(Vendor vendor, const ParticipantOptions& options,
                                              EventHandler on_event);

template <class T>
class Writer {
 public:
  Writer(Participant& p, const QosProfile& qos) : w_(p.make_writer(TopicOf<T>::id, qos)) {}
  void write(const T& m) { w_->write(&m); }
  int matched_readers() const { return w_->matched_readers(); }
  // Until every matched reliable reader has acknowledged what was written (false on timeout).
  bool wait_acknowledged(std::chrono::nanoseconds timeout) {
    return w_->wait_acknowledged(timeout);
  }

 private:
  std::unique_ptr<RawWriter> w_;
};

template <class T>
class Reader {
 public:
  Reader(Participant& p, const QosProfile& qos, StepFilter filter = {})
      : r_(p.make_reader(TopicOf<T>::id, qos, {}, filter)) {}
  bool take(T& m) { return r_->take(&m); }
  bool wait(std::chrono::nanoseconds timeout) { return r_->wait(timeout); }
  int matched_writers() const { return r_->matched_writers(); }

 private:
  std::unique_ptr<RawReader> r_;
};

}  // namespace blf::bus
