// TEMPORARY STUB (replaced by the backend implementation).
#include "bus/fastdds/participant.hpp"

namespace blf::bus {

std::unique_ptr<Participant> make_fastdds_participant(const ParticipantOptions&, EventHandler) {
  throw BusError("not built");
}

}  // namespace blf::bus
