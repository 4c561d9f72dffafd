#pragma once
// Fast DDS backend entry point. This header includes no vendor header.
#include "bus/bus.hpp"

namespace blf::bus {

// Loads $FASTRTPS_DEFAULT_PROFILES_FILE (required) and refuses to start (BusError) if the loaded
// participant profile still uses the builtin transports: a missing or misspelled profile would
// otherwise run on every interface with multicast (docs/dds.md).
std::unique_ptr<Participant> make_fastdds_participant(const ParticipantOptions& options,
                                                      EventHandler on_event);

}  // namespace blf::bus
