// Fast DDS backend of the bus seam, on the DDS-layer C++ API (eprosima::fastdds::dds, 2.9).
//
// The shared Core (participant, publisher, subscriber, topics, listeners) and endpoint creation:
// core.hpp. The one registered type per topic, which also carries raw CDR for recording and
// replay: cdr_type.hpp. The endpoints: endpoints.hpp.
//
// Threading: make_* may be called from any thread (the topic table is locked). write() and
// take() keep no shared scratch state. Status listeners: status.hpp. Type-mismatch detection from
// discovery: discovery.hpp. QoS mapping and the loopback check: qos_map.hpp.
#include "bus/fastdds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "bus/fastdds/core.hpp"
#include "bus/fastdds/endpoints.hpp"
#include "bus/fastdds/foreign.hpp"
#include "bus/fastdds/qos_map.hpp"

namespace blf::bus {
namespace {

namespace dds = eprosima::fastdds::dds;
using namespace fastdds_impl;

constexpr const char* kProfilesVar = "FASTRTPS_DEFAULT_PROFILES_FILE";

class FastParticipant final : public Participant {
 public:
  explicit FastParticipant(std::shared_ptr<Core> core) : core_(std::move(core)) {}
  Vendor vendor() const override { return Vendor::kFastDds; }

  std::unique_ptr<RawWriter> make_writer(TopicId topic, const QosProfile& qos,
                                         std::string_view name) override {
    switch (topic) {
#define BLF_FAST_WRITER(Type, Name) \
  case TopicId::k##Type:            \
    return std::make_unique<FastWriter<msg::Type>>(core_, or_default(name, Name), qos);
      BLF_FOR_EACH_TOPIC(BLF_FAST_WRITER)
#undef BLF_FAST_WRITER
    }
    throw BusError("Fast DDS: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

  std::unique_ptr<RawReader> make_reader(TopicId topic, const QosProfile& qos,
                                         std::string_view name, StepFilter filter) override {
    switch (topic) {
#define BLF_FAST_READER(Type, Name) \
  case TopicId::k##Type:            \
    return std::make_unique<FastReader<msg::Type>>(core_, or_default(name, Name), qos, filter);
      BLF_FOR_EACH_TOPIC(BLF_FAST_READER)
#undef BLF_FAST_READER
    }
    throw BusError("Fast DDS: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

  std::unique_ptr<RawCdrReader> make_cdr_reader(TopicId topic, const QosProfile& qos) override {
    switch (topic) {
#define BLF_FAST_CDR_READER(Type, Name) \
  case TopicId::k##Type:                \
    return std::make_unique<FastCdrReader<msg::Type>>(core_, Name, qos);
      BLF_FOR_EACH_TOPIC(BLF_FAST_CDR_READER)
#undef BLF_FAST_CDR_READER
    }
    throw BusError("Fast DDS: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

  std::unique_ptr<RawCdrWriter> make_cdr_writer(TopicId topic, const QosProfile& qos) override {
    switch (topic) {
#define BLF_FAST_CDR_WRITER(Type, Name) \
  case TopicId::k##Type:                \
    return std::make_unique<FastCdrWriter<msg::Type>>(core_, Name, qos);
      BLF_FOR_EACH_TOPIC(BLF_FAST_CDR_WRITER)
#undef BLF_FAST_CDR_WRITER
    }
    throw BusError("Fast DDS: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

  std::unique_ptr<RawCdrWriter> make_foreign_writer(ForeignType type, const std::string& name,
                                                    const QosProfile& qos) override {
    return std::make_unique<FastForeignWriter>(core_, type, name, qos);
  }
  std::unique_ptr<RawCdrReader> make_foreign_reader(ForeignType type, const std::string& name,
                                                    const QosProfile& qos) override {
    return std::make_unique<FastForeignReader>(core_, type, name, qos);
  }
  std::vector<RemoteWriter> remote_writers() const override {
    return core_->discovery.remote_writers();
  }

 private:
  static std::string or_default(std::string_view name, const char* own) {
    return name.empty() ? std::string(own) : std::string(name);
  }
  std::shared_ptr<Core> core_;
};

}  // namespace

std::unique_ptr<Participant> make_fastdds_participant(const ParticipantOptions& options,
                                                      EventHandler on_event) {
  // The guard (docs/dds.md): a missing or misspelled profile would make Fast DDS log an error and
  // run on every interface with multicast. Check before anything touches the network.
  const char* file = std::getenv(kProfilesVar);
  if (file == nullptr || *file == '\0')
    throw BusError(std::string("Fast DDS: ") + kProfilesVar +
                   " is not set; point it at the loopback profile deploy/dds/fastdds_loopback.xml");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw BusError(std::string("Fast DDS: ") + kProfilesVar + "='" + file +
                   "' does not name an existing file");
  auto* factory = dds::DomainParticipantFactory::get_instance();
  // Loads the XML once per process; it always returns OK, even for a file it could not parse,
  // hence the check of what it actually produced.
  if (factory->load_profiles() != ReturnCode_t::RETCODE_OK)
    throw BusError(std::string("Fast DDS: cannot load ") + kProfilesVar + "='" + file + "'");
  const std::string problem = loopback_problem(factory->get_default_participant_qos());
  if (!problem.empty())
    throw BusError(std::string("Fast DDS refuses to start: the profile ") + kProfilesVar + "='" +
                   file + "' did not take effect: " + problem);
  return std::make_unique<FastParticipant>(std::make_shared<Core>(options, std::move(on_event)));
}

}  // namespace blf::bus
