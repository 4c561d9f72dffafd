#include "scenario/yaml_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

#include "scenario/scenario.hpp"

namespace blf::scenario_detail {
namespace {

std::string join_key(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::string join_index(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

// Parses the whole of `s` as T (YAML allows a leading '+', from_chars does not).
// Returns errc() on success, result_out_of_range for a well-formed but too large value.
template <typename T>
std::errc parse_all(std::string_view s, T& out) {
  if (s.size() > 1 && s.front() == '+' && s[1] != '-') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, out);
  if (ptr != end) return std::errc::invalid_argument;
  return ec;
}

template <typename T>
bool parses(std::string_view s, T& out) {
  return parse_all(s, out) == std::errc();
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0U : 1U)});
      diag = up;
    }
  }
  return row[b.size()];
}

// "did you mean" for a unique prefix match ("omega" -> "omega_rad_s") or a near miss.
std::string unknown_key_problem(std::string_view key,
                                const std::vector<std::string_view>& allowed) {
  std::vector<std::string_view> prefix;
  for (std::string_view a : allowed) {
    if ((key.size() >= 3 && a.starts_with(key)) || (a.size() >= 3 && key.starts_with(a))) {
      prefix.push_back(a);
    }
  }
  if (prefix.size() == 1) return "unknown key (did you mean '" + std::string(prefix[0]) + "'?)";
  std::string_view best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (std::string_view a : allowed) {
    const std::size_t d = edit_distance(key, a);
    if (d < best_d) {
      best_d = d;
      best = a;
    }
  }
  if (!best.empty() && best_d <= std::max<std::size_t>(2, best.size() / 4)) {
    return "unknown key (did you mean '" + std::string(best) + "'?)";
  }
  std::string list;
  for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
  return "unknown key (allowed here: " + list + ")";
}

}  // namespace

bool Range::contains(double x) const {
  const bool lo_ok = lo_open ? x > lo : x >= lo;
  const bool hi_ok = hi_open ? x < hi : x <= hi;
  return lo_ok && hi_ok;
}

std::string Range::describe() const {
  const bool has_lo = std::isfinite(lo);
  const bool has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    return std::string("in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " +
           format_number(hi) + (hi_open ? ")" : "]");
  }
  if (has_lo) return (lo_open ? "> " : ">= ") + format_number(lo);
  if (has_hi) return (hi_open ? "< " : "<= ") + format_number(hi);
  return "finite";
}

std::string format_number(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", x);
  return buf;
}

// ---------------------------------------------------------------------------------------------
// Value

Value::Value(YAML::Node node, std::string path, std::string origin)
    : node_(std::move(node)), path_(std::move(path)), origin_(std::move(origin)) {}

void Value::fail(const std::string& problem) const {
  throw ScenarioError(origin_, path_.empty() ? "<root>" : path_, problem);
}

std::string Value::describe() const {
  if (is_null()) return "null";
  if (node_.IsMap()) return "a map";
  if (node_.IsSequence()) {
    const std::size_t n = node_.size();
    return "a list of " + std::to_string(n) + (n == 1 ? " element" : " elements");
  }
  if (node_.Tag() == "!") return "\"" + node_.Scalar() + "\"";  // quoted: a string
  return "'" + node_.Scalar() + "'";
}

const std::string& Value::plain_scalar(const char* expected) const {
  if (is_null() || !node_.IsScalar() || node_.Tag() == "!") {
    fail(std::string("expected ") + expected + " (got " + describe() + ")");
  }
  return node_.Scalar();
}

Value Value::element(std::size_t i) const {
  return Value(node_[i], join_index(path_, i), origin_);
}

Map Value::map(std::initializer_list<std::string_view> allowed) const {
  return map(std::vector<std::string_view>(allowed));
}

Map Value::map(const std::vector<std::string_view>& allowed_keys) const {
  if (is_null() || !node_.IsMap()) fail("expected a map (got " + describe() + ")");
  std::vector<std::string> seen;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) fail("map keys must be plain names");
    const std::string& key = kv.first.Scalar();
    const std::string key_path = join_key(path_, key);
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
      throw ScenarioError(origin_, key_path, "duplicate key");
    }
    seen.push_back(key);
    if (std::find(allowed_keys.begin(), allowed_keys.end(), key) == allowed_keys.end()) {
      throw ScenarioError(origin_, key_path, unknown_key_problem(key, allowed_keys));
    }
  }
  return Map(*this, node_, std::move(allowed_keys));
}

std::vector<Value> Value::list() const {
  if (is_null() || !node_.IsSequence()) fail("expected a list (got " + describe() + ")");
  std::vector<Value> out;
  out.reserve(node_.size());
  for (std::size_t i = 0; i < node_.size(); ++i) out.push_back(element(i));
  return out;
}

double Value::number(const Range& r) const {
  const std::string& s = plain_scalar("a number");
  double x = 0.0;
  const std::errc ec = parse_all(s, x);
  if (ec == std::errc::result_out_of_range) fail("number out of range (got " + s + ")");
  if (ec != std::errc()) fail("expected a number (got '" + s + "')");
  if (!std::isfinite(x)) fail("expected a finite number (got " + s + ")");
  if (!r.contains(x)) fail("must be " + r.describe() + " (got " + s + ")");
  return x;
}

long long Value::integer(long long min, long long max) const {
  const std::string& s = plain_scalar("an integer");
  long long v = 0;
  const std::errc ec = parse_all(s, v);
  if (ec == std::errc::result_out_of_range) fail("integer out of range (got " + s + ")");
  if (ec != std::errc()) {
    double x = 0.0;
    fail("expected an integer (got " + (parses(s, x) ? s : "'" + s + "'") + ")");
  }
  if (v < min) fail("must be >= " + std::to_string(min) + " (got " + s + ")");
  if (v > max) fail("must be <= " + std::to_string(max) + " (got " + s + ")");
  return v;
}

std::uint64_t Value::unsigned_integer() const {
  const std::string& s = plain_scalar("a non-negative integer");
  std::uint64_t v = 0;
  const std::errc ec = parse_all(s, v);
  if (ec == std::errc::result_out_of_range) fail("integer out of range (got " + s + ")");
  if (ec != std::errc()) fail("expected a non-negative integer (got " + s + ")");
  return v;
}

bool Value::boolean() const {
  const std::string& s = plain_scalar("true or false");
  if (s == "true" || s == "True" || s == "TRUE") return true;
  if (s == "false" || s == "False" || s == "FALSE") return false;
  fail("expected true or false (got '" + s + "')");
}

std::string Value::string() const {
  if (is_null() || !node_.IsScalar()) fail("expected a string (got " + describe() + ")");
  return node_.Scalar();
}

std::string Value::choice(std::initializer_list<std::string_view> options) const {
  std::string s = string();
  std::string list;
  for (std::string_view o : options) {
    if (s == o) return s;
    list += (list.empty() ? "" : ", ") + std::string(o);
  }
  fail("must be one of: " + list + " (got '" + s + "')");
}

Vec3 Value::vec3(const Range& r) const {
  if (is_null() || !node_.IsSequence() || node_.size() != 3) {
    fail("expected a list of 3 numbers (got " + describe() + ")");
  }
  return Vec3(element(0).number(r), element(1).number(r), element(2).number(r));
}

Mat3 Value::mat3() const {
  const char* expected = "expected 3 diagonal entries or a 3x3 list of lists";
  if (is_null() || !node_.IsSequence() || node_.size() != 3) {
    fail(std::string(expected) + " (got " + describe() + ")");
  }
  std::size_t rows = 0;
  for (std::size_t i = 0; i < 3; ++i) rows += node_[i].IsSequence() ? 1U : 0U;
  if (rows == 0)
    return Vec3(element(0).number(), element(1).number(), element(2).number()).asDiagonal();
  if (rows != 3) fail(std::string(expected) + " (got a mix of numbers and lists)");
  Mat3 m;
  for (Eigen::Index i = 0; i < 3; ++i)
    m.row(i) = element(static_cast<std::size_t>(i)).vec3().transpose();
  return m;
}

// ---------------------------------------------------------------------------------------------
// Map

Map::Map(Value self, YAML::Node node, std::vector<std::string_view> allowed)
    : self_(std::move(self)), node_(std::move(node)), allowed_(std::move(allowed)) {}

void Map::check_allowed(std::string_view key) const {
  if (std::find(allowed_.begin(), allowed_.end(), key) == allowed_.end()) {
    throw std::logic_error("scenario loader reads undeclared key " + join_key(self_.path(), key));
  }
}

bool Map::has(std::string_view key) const {
  check_allowed(key);
  const YAML::Node& n = node_;
  return n[std::string(key)].IsDefined();
}

std::optional<Value> Map::find(std::string_view key) const {
  if (!has(key)) return std::nullopt;
  const YAML::Node& n = node_;
  return Value(n[std::string(key)], join_key(self_.path(), key), self_.origin());
}

Value Map::at(std::string_view key) const {
  std::optional<Value> v = find(key);
  if (!v) throw ScenarioError(self_.origin(), join_key(self_.path(), key), "required key missing");
  return *v;
}

void Map::get(std::string_view key, double& out, const Range& r) const {
  if (auto v = find(key)) out = v->number(r);
}

void Map::get(std::string_view key, bool& out) const {
  if (auto v = find(key)) out = v->boolean();
}

void Map::get(std::string_view key, Vec3& out, const Range& r) const {
  if (auto v = find(key)) out = v->vec3(r);
}

// ---------------------------------------------------------------------------------------------
// Overrides

namespace {

struct PathToken {
  std::string name;                  // the component as written
  std::optional<std::size_t> index;  // set when the component is a number
  bool bracketed = false;            // written as [i]: must address a list
};

std::string trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return std::string(s.substr(first, last - first + 1));
}

std::optional<std::size_t> parse_index(std::string_view s) {
  std::size_t i = 0;
  if (s.empty() || s.front() == '+' || !parses(s, i)) return std::nullopt;
  return i;
}

// "obstacles[2].safety_radius_m" or "obstacles.2.safety_radius_m" -> tokens.
std::vector<PathToken> tokenize(const std::string& key, const std::string& origin) {
  std::vector<PathToken> out;
  std::size_t start = 0;
  while (start <= key.size()) {
    std::size_t dot = key.find('.', start);
    if (dot == std::string::npos) dot = key.size();
    std::string_view seg(key.data() + start, dot - start);
    const std::size_t bracket = seg.find('[');
    std::string_view name = seg.substr(0, bracket);
    if (name.empty()) throw ScenarioError(origin, key, "empty component in override key");
    out.push_back({std::string(name), parse_index(name), false});
    std::string_view rest =
        bracket == std::string_view::npos ? std::string_view{} : seg.substr(bracket);
    while (!rest.empty()) {
      const std::size_t close = rest.find(']');
      std::optional<std::size_t> idx;
      if (rest.front() == '[' && close != std::string_view::npos)
        idx = parse_index(rest.substr(1, close - 1));
      if (!idx) throw ScenarioError(origin, key, "malformed list index in override key");
      out.push_back({std::string(rest.substr(0, close + 1)), idx, true});
      rest.remove_prefix(close + 1);
    }
    start = dot + 1;
  }
  return out;
}

}  // namespace

void apply_override(YAML::Node& root, const std::string& spec, const std::string& origin) {
  const std::size_t eq = spec.find('=');
  if (eq == std::string::npos) {
    throw ScenarioError(origin, "<override>", "expected 'dotted.key=value' (got '" + spec + "')");
  }
  const std::string key = trim(std::string_view(spec).substr(0, eq));
  const std::string text = trim(std::string_view(spec).substr(eq + 1));
  if (key.empty()) throw ScenarioError(origin, "<override>", "empty key in '" + spec + "'");
  const std::vector<PathToken> tokens = tokenize(key, origin);
  if (text.empty()) throw ScenarioError(origin, key, "override has no value (write key=value)");
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(origin, key, "override value is not valid YAML: " + e.msg);
  }

  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  YAML::Node cur = root;  // shares root's data; rebound with reset(), never assigned
  std::string where = "<root>";
  for (std::size_t t = 0; t < tokens.size(); ++t) {
    const PathToken& tok = tokens[t];
    const bool last = t + 1 == tokens.size();
    YAML::Node next;
    if (cur.IsSequence()) {
      if (!tok.index) {
        throw ScenarioError(origin, key,
                            "'" + where + "' is a list; '" + tok.name + "' is not an index");
      }
      if (*tok.index >= cur.size()) {
        throw ScenarioError(origin, key,
                            "index " + std::to_string(*tok.index) + " is out of range ('" + where +
                                "' has " + std::to_string(cur.size()) + " elements)");
      }
      where = join_index(where, *tok.index);
      next.reset(cur[*tok.index]);
    } else if (cur.IsMap()) {
      if (tok.bracketed) throw ScenarioError(origin, key, "'" + where + "' is a map, not a list");
      where = t == 0 ? tok.name : join_key(where, tok.name);
      next.reset(cur[tok.name]);
      if (!last && (!next.IsDefined() || next.IsNull())) next = YAML::Node(YAML::NodeType::Map);
    } else {
      throw ScenarioError(origin, key, "'" + where + "' is a single value, not a map or list");
    }
    if (last) {
      next = value;  // assigns through to the tree
    } else {
      cur.reset(next);
    }
  }
}

}  // namespace blf::scenario_detail
