#include "scenario/faults_reader.hpp"

#include <string>

#include "node/topology.hpp"
#include "scenario/declared_reader.hpp"

namespace blf::scenario_detail {

namespace {

// The links a fault may act on: every consumer of a stream in the manifest (idl/blf_msgs.idl).
// The NavigationGoal is durable state, not a stream, and the recorder records the wire as it is.
const std::vector<LinkDecl>& fault_links() {
  static const std::vector<LinkDecl> links = [] {
    std::vector<LinkDecl> out;
    const Topology& t = Topology::standard();
    for (LinkDecl& l : t.links()) {
      if (t.topic(l.topic)->rate != topology::Rate::kOnce) out.push_back(std::move(l));
    }
    return out;
  }();
  return links;
}

constexpr double kMs = 1e-3;
const Range kProbability = interval(0, false, 1, false);

// latency_ms: 5 | {uniform: [min, max]} | {normal: {mean: m, stddev: s, floor: f}}
fault::LatencySpec read_latency(const Value& v) {
  fault::LatencySpec l;
  if (!v.is_map()) {
    const double fixed_ms = v.number(ge(0));
    l.kind = fixed_ms > 0 ? fault::LatencySpec::Kind::kFixed : fault::LatencySpec::Kind::kNone;
    l.fixed_s = fixed_ms * kMs;
    return l;
  }
  const Map m = v.map({"uniform", "normal"});
  if (m.has("uniform") == m.has("normal")) v.fail("give exactly one of uniform, normal");
  if (auto u = m.find("uniform")) {
    const std::vector<Value> b = u->list();
    if (b.size() != 2) u->fail("expected [min, max] in ms");
    l.kind = fault::LatencySpec::Kind::kUniform;
    l.min_s = b[0].number(ge(0)) * kMs;
    l.max_s = b[1].number(ge(0)) * kMs;
    if (l.max_s < l.min_s) u->fail("max must be >= min");
  } else {
    const Map n = m.at("normal").map({"mean", "stddev", "floor"});
    l.kind = fault::LatencySpec::Kind::kNormal;
    l.mean_s = n.at("mean").number(ge(0)) * kMs;
    l.stddev_s = n.at("stddev").number(ge(0)) * kMs;
    double floor_ms = 0.0;
    n.get("floor", floor_ms, ge(0));
    l.floor_s = floor_ms * kMs;
  }
  return l;
}

fault::LinkFaultSpec read_link(const Value& v) {
  const Map m =
      v.map({"topic", "writer", "reader", "latency_ms", "drop_probability", "burst", "outages",
             "duplicate_probability", "reorder_probability", "reorder_delay_ms"});
  fault::LinkFaultSpec l;
  const Value topic = m.at("topic");
  l.topic = topic.string();
  std::string writer;
  bool known_topic = false, known_reader = false;
  if (auto r = m.find("reader")) l.reader = r->string();
  for (const LinkDecl& n : fault_links()) {
    if (l.topic != n.topic) continue;
    known_topic = true;
    writer = n.writer;
    known_reader = known_reader || l.reader.empty() || l.reader == n.reader;
  }
  if (!known_topic) {
    std::string names;
    for (const LinkDecl& n : fault_links()) {
      if (names.find(n.topic) == std::string::npos)
        names += std::string(names.empty() ? "" : ", ") + n.topic;
    }
    topic.fail("no fault can act on '" + l.topic + "' (one of: " + names + ")");
  }
  if (!known_reader) m.at("reader").fail("'" + l.reader + "' does not read " + l.topic);
  if (auto w = m.find("writer")) {
    if (w->string() != writer) w->fail(l.topic + " is written by " + writer);
  }
  if (auto lat = m.find("latency_ms")) l.latency = read_latency(*lat);
  m.get("drop_probability", l.drop_probability, kProbability);
  if (auto b = m.find("burst")) {
    const Map bm = b->map({"p_good_to_bad", "p_bad_to_good", "loss_in_good", "loss_in_bad"});
    fault::BurstLossSpec bs;
    bs.p_good_to_bad = bm.at("p_good_to_bad").number(kProbability);
    bs.p_bad_to_good = bm.at("p_bad_to_good").number(interval(0, true, 1, false));
    bm.get("loss_in_good", bs.loss_in_good, kProbability);
    bm.get("loss_in_bad", bs.loss_in_bad, kProbability);
    l.burst = bs;
  }
  if (auto o = m.find("outages")) {
    for (const Value& w : o->list()) {
      const Map wm = w.map({"start_s", "duration_s"});
      l.outages.push_back({wm.at("start_s").number(ge(0)), wm.at("duration_s").number(gt(0))});
    }
  }
  m.get("duplicate_probability", l.duplicate_probability, kProbability);
  m.get("reorder_probability", l.reorder_probability, kProbability);
  double reorder_ms = l.reorder_delay_s / kMs;
  m.get("reorder_delay_ms", reorder_ms, gt(0));
  l.reorder_delay_s = reorder_ms * kMs;
  return l;
}

}  // namespace

fault::FaultConfig read_faults(const Value& v) {
  fault::FaultConfig c;
  read_declared(v, fault_params(), c);
  return c;
}

FailsafeConfig read_failsafe(const Value& v) {
  const Map m = v.map({"attitude", "mixer", "position"});
  FailsafeConfig f;
  if (auto a = m.find("attitude")) {
    const Map am = read_declared(*a, failsafe_attitude_params(), f);
    if (f.attitude_descend_after_s < f.attitude_setpoint_timeout_s) {
      if (am.has("descend_after_s")) am.at("descend_after_s").fail("must be >= setpoint_timeout_s");
      am.at("setpoint_timeout_s")
          .fail("must be <= descend_after_s (" + format_number(f.attitude_descend_after_s) + ")");
    }
  }
  if (auto x = m.find("mixer")) read_declared(*x, failsafe_mixer_params(), f);
  if (auto p = m.find("position")) read_declared(*p, failsafe_position_params(), f);
  return f;
}

}  // namespace blf::scenario_detail

namespace blf {

const ParamSet<fault::FaultConfig>& fault_params() {
  using C = fault::FaultConfig;
  using scenario_detail::Value;
  static const ParamSet<C> set{
      "faults",
      "fault::FaultConfig",
      {
          {"seed",
           CustomField<C>{"integer", [](const Value& v, C& c) { c.seed = v.unsigned_integer(); },
                          [](const C&) { return std::string("the scenario's `seed`"); }},
           "",
           {},
           "",
           "0 means the scenario's `seed`"},
          {"links",
           CustomField<C>{"list",
                          [](const Value& v, C& c) {
                            for (const Value& item : v.list()) {
                              c.links.push_back(scenario_detail::read_link(item));
                            }
                          },
                          [](const C&) { return std::string("none"); }},
           "",
           {},
           "",
           "one fault spec per link, `faults.links[i]` below"},
      }};
  return set;
}

}  // namespace blf
