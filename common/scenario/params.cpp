// The docs' tables from the declarations (params_plant.cpp, params_control.cpp,
// faults_reader.cpp), and the list of declared sections.
#include "scenario/params.hpp"

#include <functional>
#include <memory>
#include <stdexcept>
#include <utility>

namespace blf {
namespace {

using scenario_detail::format_number;

std::string vec3_text(const Vec3& v) {
  return "`[" + format_number(v.x()) + ", " + format_number(v.y()) + ", " + format_number(v.z()) +
         "]`";
}

std::string mat3_text(const Mat3& m) {
  if (m.isZero(0.0)) return "zero";
  if (m.isDiagonal(0.0)) {
    const Vec3 d = m.diagonal();
    return "diag(" + format_number(d.x()) + ", " + format_number(d.y()) + ", " +
           format_number(d.z()) + ")";
  }
  std::string out = "`[";
  for (int i = 0; i < 3; ++i) {
    out += i ? ", " : "";
    out += "[" + format_number(m(i, 0)) + ", " + format_number(m(i, 1)) + ", " +
           format_number(m(i, 2)) + "]";
  }
  return out + "]`";
}

std::string bool_text(bool b) {
  return b ? "true" : "false";
}

// One table row per parameter: | key | type | unit | default | range | paper | meaning |
template <class T>
std::string rows(const ParamSet<T>& set) {
  // The struct's member initializers are the defaults. (On the heap: GCC 12 -Warray-bounds
  // otherwise flags the visitor's never-taken branches for a small struct such as OutputConfig.)
  static const std::unique_ptr<const T> owned = std::make_unique<const T>();
  const T& defaults = *owned;
  std::string out;
  for (const Param<T>& p : set.params) {
    std::string type, def, range;
    std::visit(
        [&](const auto& field) {
          using F = std::remove_cvref_t<decltype(field)>;
          if constexpr (std::is_same_v<F, double T::*>) {
            type = "number";
            def = format_number(defaults.*field / p.scale);
            range = p.range.describe();
          } else if constexpr (std::is_same_v<F, int T::*>) {
            type = "integer";
            def = std::to_string(defaults.*field);
            range = p.range.describe();
          } else if constexpr (std::is_same_v<F, bool T::*>) {
            type = "bool";
            def = bool_text(defaults.*field);
          } else if constexpr (std::is_same_v<F, std::optional<bool> T::*>) {
            type = "`auto` \\| `true` \\| `false`";
            const std::optional<bool>& v = defaults.*field;
            def = v ? bool_text(*v) : "`auto`";
          } else if constexpr (std::is_same_v<F, Vec3 T::*>) {
            type = "vec3";
            def = vec3_text(defaults.*field / p.scale);
            if (p.range.describe() != "finite") range = "each " + p.range.describe();
          } else if constexpr (std::is_same_v<F, MatrixField<T>>) {
            type = "mat3";
            def = mat3_text(defaults.*(field.field));
            range = field.kind == MatrixKind::kPositiveDefinite ? "symmetric positive definite"
                                                                : "symmetric PSD";
          } else {
            type = std::string(field.type);
            def = field.show_default ? field.show_default(defaults) : "";
          }
        },
        p.field);
    if (p.required) def = "**required**";
    out += "| `" + std::string(p.key) + "` | " + type + " | " + std::string(p.unit) + " | " + def +
           " | " + range + " | " + std::string(p.symbol) + " | " + std::string(p.meaning) + " |\n";
  }
  return out;
}

struct SectionRows {
  std::string_view section;
  std::function<std::string()> rows;
};

template <class T>
SectionRows entry(const ParamSet<T>& set) {
  return {set.section, [&set] { return rows(set); }};
}

// In the order of the file and of docs/scenario_schema.md.
const std::vector<SectionRows>& registry() {
  static const std::vector<SectionRows> r = [] {
    std::vector<SectionRows> out = {
        entry(top_level_params()),
        entry(rate_params()),
        entry(vehicle_params()),
        entry(rotor_params()),
        entry(initial_state_params()),
        entry(disturbance_params()),
        entry(goal_params()),
        entry(obstacle_params()),
        entry(radius_variation_params()),
        entry(vehicle_entry_params()),
        entry(blf_gain_params()),
        entry(position_option_params()),
        entry(obstacle_default_params()),
        entry(safety_filter_params()),
        entry(disturbance_observer_params()),
        entry(amfc_params()),
        entry(attitude_option_params()),
        entry(cascaded_attitude_params()),
    };
    for (const ParamSet<FixesConfig>* f : fix_params()) out.push_back(entry(*f));
    for (SectionRows e :
         {entry(chance_params()), entry(perception_params()), entry(sensor_params()),
          entry(estimator_params()), entry(fault_params()), entry(link_fault_params()),
          entry(burst_loss_params()), entry(failsafe_attitude_params()),
          entry(failsafe_mixer_params()), entry(failsafe_plant_params()),
          entry(failsafe_position_params()), entry(output_params())}) {
      out.push_back(std::move(e));
    }
    return out;
  }();
  return r;
}

}  // namespace

std::vector<std::string_view> declared_sections() {
  std::vector<std::string_view> out;
  for (const SectionRows& e : registry()) {
    if (out.empty() || out.back() != e.section) out.push_back(e.section);
  }
  return out;
}

std::string params_markdown(std::string_view section) {
  std::string body;
  for (const SectionRows& e : registry()) {
    if (e.section == section) body += e.rows();
  }
  if (body.empty()) {
    throw std::invalid_argument("no declared parameters for '" + std::string(section) + "'");
  }
  return "| key | type | unit | default | range | paper | meaning |\n"
         "|---|---|---|---|---|---|---|\n" +
         body;
}

}  // namespace blf
