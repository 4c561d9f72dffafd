#pragma once
// Cyclone DDS backend entry point (C API). This header includes no vendor header.
#include "bus/bus.hpp"

namespace blf::bus {

// Requires $CYCLONEDDS_URI (the loopback config of deploy/dds/); throws BusError otherwise.
std::unique_ptr<Participant> make_cyclonedds_participant(const ParticipantOptions& options,
                                                         EventHandler on_event);

}  // namespace blf::bus
