#include "node/topology.hpp"

#include <algorithm>
#include <stdexcept>

namespace blf {
namespace {

std::vector<std::string> split_names(std::string_view csv) {
  std::vector<std::string> out;
  while (!csv.empty()) {
    const std::size_t comma = csv.find(',');
    const std::string_view item = csv.substr(0, comma);
    if (!item.empty()) out.emplace_back(item);
    if (comma == std::string_view::npos) break;
    csv.remove_prefix(comma + 1);
  }
  return out;
}

Topology make_standard() {
  Topology t;
  for (const auto& n : topology::kNodeRows) t.add_node({n.name, n.id, n.role, n.when});
  for (const auto& r : topology::kTopicRows)
    t.add_topic(
        {r.topic, r.writer, split_names(r.readers), r.rate, r.replaces, split_names(r.peers)});
  return t;
}

}  // namespace

const Topology& Topology::standard() {
  static const Topology t = make_standard();
  return t;
}

void Topology::add_node(NodeDecl n, const std::vector<std::string>& reads) {
  if (node(n.name) != nullptr || node(n.id) != nullptr) {
    throw std::invalid_argument("topology: node '" + n.name + "' or id " + std::to_string(n.id) +
                                " declared twice");
  }
  for (const std::string& t : reads) {
    if (topic(t) == nullptr) throw std::invalid_argument("topology: no topic '" + t + "'");
  }
  const std::string name = n.name;
  nodes_.push_back(std::move(n));
  for (const std::string& t : reads) add_reader(t, name);
}

void Topology::add_topic(TopicDecl t) {
  if (topic(t.topic) != nullptr)
    throw std::invalid_argument("topology: topic '" + t.topic + "' declared twice");
  topics_.push_back(std::move(t));
}

void Topology::add_reader(const std::string& topic_name, const std::string& reader) {
  for (TopicDecl& t : topics_) {
    if (t.topic == topic_name) {
      t.readers.push_back(reader);
      return;
    }
  }
  throw std::invalid_argument("topology: no topic '" + topic_name + "'");
}

const NodeDecl* Topology::node(std::string_view name) const {
  for (const NodeDecl& n : nodes_) {
    if (n.name == name) return &n;
  }
  return nullptr;
}

const NodeDecl* Topology::node(std::uint8_t id) const {
  for (const NodeDecl& n : nodes_) {
    if (n.id == id) return &n;
  }
  return nullptr;
}

const TopicDecl* Topology::topic(std::string_view name) const {
  for (const TopicDecl& t : topics_) {
    if (t.topic == name) return &t;
  }
  return nullptr;
}

const char* Topology::name_of(std::uint8_t id) const {
  const NodeDecl* n = node(id);
  return n != nullptr ? n->name.c_str() : "unknown";
}

std::vector<std::string> Topology::flight_nodes() const {
  std::vector<std::string> out;
  for (const NodeDecl& n : nodes_) {
    if (n.role != topology::Role::kTool) out.push_back(n.name);
  }
  return out;
}

bool Topology::writes(std::string_view n, std::string_view topic_name) const {
  const TopicDecl* t = topic(topic_name);
  return t != nullptr && (t->writer == n || t->writer == "*");
}

bool Topology::reads(std::string_view n, std::string_view topic_name) const {
  const TopicDecl* t = topic(topic_name);
  if (t == nullptr) return false;
  return std::any_of(t->readers.begin(), t->readers.end(),
                     [&](const std::string& r) { return r == n || r == "*"; });
}

bool Topology::reads_from_peers(std::string_view n, std::string_view topic_name) const {
  const TopicDecl* t = topic(topic_name);
  return t != nullptr && std::find(t->peers.begin(), t->peers.end(), n) != t->peers.end();
}

std::vector<std::string> Topology::inputs_of(std::string_view n) const {
  std::vector<std::string> out;
  for (const TopicDecl& t : topics_) {
    if (std::find(t.readers.begin(), t.readers.end(), n) != t.readers.end()) out.push_back(t.topic);
  }
  return out;
}

std::vector<std::string> Topology::outputs_of(std::string_view n) const {
  std::vector<std::string> out;
  for (const TopicDecl& t : topics_) {
    if (t.writer == n) out.push_back(t.topic);
  }
  return out;
}

int Topology::readers_among(std::string_view topic_name,
                            const std::vector<std::string>& running) const {
  const auto is_running = [&](const std::string& n) {
    return std::find(running.begin(), running.end(), n) != running.end();
  };
  int count = 0;
  for (const std::string& n : running) {
    if (!reads(n, topic_name)) continue;
    const bool replaced = std::any_of(topics_.begin(), topics_.end(), [&](const TopicDecl& t) {
      return t.replaces == topic_name && is_running(t.writer) && reads(n, t.topic);
    });
    count += replaced ? 0 : 1;
  }
  return count;
}

bool Topology::written_among(std::string_view topic_name,
                             const std::vector<std::string>& running) const {
  const auto is_running = [&](const std::string& n) {
    return std::find(running.begin(), running.end(), n) != running.end();
  };
  const TopicDecl* d = topic(topic_name);
  if (d == nullptr || d->writer == "*" || !is_running(d->writer)) return false;
  return d->readers.empty() ||
         std::any_of(d->readers.begin(), d->readers.end(),
                     [&](const auto& r) { return r == "*" || is_running(r); });
}

std::vector<LinkDecl> Topology::links() const {
  std::vector<LinkDecl> out;
  for (const TopicDecl& t : topics_) {
    if (t.writer == "*") continue;
    for (const std::string& r : t.readers) {
      if (r != "*") out.push_back({t.topic, t.writer, r});
    }
  }
  return out;
}

}  // namespace blf
