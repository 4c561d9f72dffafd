#pragma once
// Topic identities from the generated message list (idl/blf_msgs.idl): what nodes and the bus
// agree on. No middleware here.
#include <cstddef>

#include "messages.hpp"

namespace blf::bus {

enum class TopicId : int {
#define BLF_TOPIC_ID(Type, Name) k##Type,
  BLF_FOR_EACH_TOPIC(BLF_TOPIC_ID)
#undef BLF_TOPIC_ID
};
#define BLF_TOPIC_ONE(Type, Name) +1
inline constexpr std::size_t kTopicCount = 0 BLF_FOR_EACH_TOPIC(BLF_TOPIC_ONE);
#undef BLF_TOPIC_ONE
inline const char* topic_name(TopicId id) {
  switch (id) {
#define BLF_TOPIC_NAME(Type, Name) \
  case TopicId::k##Type:           \
    return Name;
    BLF_FOR_EACH_TOPIC(BLF_TOPIC_NAME)
#undef BLF_TOPIC_NAME
  }
  return "unknown";
}

template <class T>
struct TopicOf;
#define BLF_TOPIC_OF(Type, Name)                    \
  template <>                                       \
  struct TopicOf<msg::Type> {                       \
    static constexpr TopicId id = TopicId::k##Type; \
    static constexpr const char* name = Name;       \
  };
BLF_FOR_EACH_TOPIC(BLF_TOPIC_OF)
#undef BLF_TOPIC_OF

// Calls f(static_cast<const T*>(nullptr)) with the message type of `id`.
template <class F>
decltype(auto) with_topic_type(TopicId id, F&& f) {
  switch (id) {
#define BLF_TOPIC_CASE(Type, Name) \
  case TopicId::k##Type:           \
    return f(static_cast<const msg::Type*>(nullptr));
    BLF_FOR_EACH_TOPIC(BLF_TOPIC_CASE)
#undef BLF_TOPIC_CASE
  }
  return f(static_cast<const msg::ServiceStatus*>(nullptr));
}

}  // namespace blf::bus
