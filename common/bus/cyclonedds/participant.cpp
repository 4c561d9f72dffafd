// TEMPORARY STUB (replaced by the backend implementation).
#include "bus/cyclonedds/participant.hpp"

namespace blf::bus {

std::unique_ptr<Participant> make_cyclonedds_participant(const ParticipantOptions&, EventHandler) {
  throw BusError("not built");
}

}  // namespace blf::bus
