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
  fault::LinkFaultSpec l;
  const Map m = read_declared(v, link_fault_params(), l, {"burst"});
  std::string writer;
  bool known_topic = false, known_reader = false;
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
    m.at("topic").fail("no fault can act on '" + l.topic + "' (one of: " + names + ")");
  }
  if (!known_reader) m.at("reader").fail("'" + l.reader + "' does not read " + l.topic);
  if (auto w = m.find("writer")) {
    if (w->string() != writer) w->fail(l.topic + " is written by " + writer);
  }
  if (auto b = m.find("burst")) {
    fault::BurstLossSpec bs;
    read_declared(*b, burst_loss_params(), bs);
    l.burst = bs;
  }
  return l;
}

}  // namespace

fault::FaultConfig read_faults(const Value& v) {
  fault::FaultConfig c;
  read_declared(v, fault_params(), c);
  return c;
}

FailsafeConfig read_failsafe(const Value& v) {
  const Map m = v.map({"attitude", "mixer", "plant", "position"});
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
  if (auto x = m.find("plant")) read_declared(*x, failsafe_plant_params(), f);
  if (auto p = m.find("position")) read_declared(*p, failsafe_position_params(), f);
  return f;
}

}  // namespace blf::scenario_detail

namespace blf {

using scenario_detail::ge;
using scenario_detail::gt;
using scenario_detail::interval;

const ParamSet<fault::LinkFaultSpec>& link_fault_params() {
  using C = fault::LinkFaultSpec;
  using scenario_detail::kProbability;
  using scenario_detail::Value;
  static const ParamSet<C> set{
      "faults.links[]",
      "fault::LinkFaultSpec",
      {
          {"topic",
           CustomField<C>{"string", [](const Value& v, C& l) { l.topic = v.string(); }, nullptr},
           "",
           {},
           "",
           "a stream of the manifest (idl/blf_msgs.idl) that a node reads",
           kRequired},
          {"reader",
           CustomField<C>{"string", [](const Value& v, C& l) { l.reader = v.string(); },
                          [](const C&) { return std::string("every reader"); }},
           "",
           {},
           "",
           "a node that reads the topic"},
          {"writer",
           CustomField<C>{"string", [](const Value& v, C&) { v.string(); }, nullptr},
           "",
           {},
           "",
           "the topic's writer; checked, not stored"},
          {"latency_ms",
           CustomField<C>{
               "number, `{uniform: [min, max]}` or `{normal: {mean, stddev, floor}}`",
               [](const Value& v, C& l) { l.latency = scenario_detail::read_latency(v); },
               [](const C&) { return std::string("0"); }},
           "ms",
           {},
           "",
           "each >= 0; max >= min"},
          {"drop_probability", &C::drop_probability, "", kProbability, "", "Bernoulli loss"},
          {"outages",
           CustomField<C>{"list of `{start_s, duration_s}`",
                          [](const Value& v, C& l) {
                            for (const Value& w : v.list()) {
                              const scenario_detail::Map wm = w.map({"start_s", "duration_s"});
                              l.outages.push_back({wm.at("start_s").number(ge(0)),
                                                   wm.at("duration_s").number(gt(0))});
                            }
                          },
                          [](const C&) { return std::string("none"); }},
           "s",
           {},
           "",
           "start >= 0, duration > 0; nothing is delivered inside"},
          {"duplicate_probability", &C::duplicate_probability, "", kProbability, "",
           "a second copy right after the first"},
          {"reorder_probability", &C::reorder_probability, "", kProbability, "",
           "held back by reorder_delay_ms more than its latency"},
          {"reorder_delay_ms", &C::reorder_delay_s, "ms", gt(0), "", "", false, 1e-3},
      }};
  return set;
}

const ParamSet<fault::BurstLossSpec>& burst_loss_params() {
  using C = fault::BurstLossSpec;
  using scenario_detail::kProbability;
  static const ParamSet<C> set{
      "faults.links[].burst",
      "fault::BurstLossSpec",
      {
          {"p_good_to_bad", &C::p_good_to_bad, "", kProbability, "",
           "Gilbert-Elliott: per sample, good to bad", kRequired},
          {"p_bad_to_good", &C::p_bad_to_good, "", interval(0, true, 1, false), "",
           "per sample, bad to good", kRequired},
          {"loss_in_good", &C::loss_in_good, "", kProbability, "", ""},
          {"loss_in_bad", &C::loss_in_bad, "", kProbability, "", ""},
      }};
  return set;
}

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
