// What a reader accepts (common/node/input_check.hpp): each kind of bad sample is refused with
// its reason, good ones pass, and NodeLinks drops and counts the refused before any node sees
// them.
#include "node/input_check.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "node/node_links.hpp"
#include "nodes/mixer_node.hpp"
#include "nodes/position_node.hpp"
#include "scenario/scenario.hpp"

namespace blf {
namespace {

using node::Rejection;

const std::string kDir = BLF_SCENARIO_DIR;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

node::InputLimits limits() {
  node::InputLimits l;
  l.plant_hz = 1000.0;
  l.rotor_speed_max_rad_s = 1213.0;
  return l;
}

msg::VehicleState state_at(std::uint64_t k) {
  msg::VehicleState m{};
  m.stamp = {k, static_cast<double>(k) * 1e-3, 0, k};
  m.rotor_speed_rad_s = {700, 700, 700, 700};
  return m;
}

TEST(InputCheck, AGoodSampleOfEachInputPasses) {
  const node::InputLimits l = limits();
  EXPECT_EQ(check_content(state_at(3), l), Rejection::kNone);
  msg::RotorCommand rc{};
  rc.rotor_speed_rad_s = {0, 500, 1213, 1000};
  EXPECT_EQ(check_content(rc, l), Rejection::kNone);
  msg::ThrustTorque tt{};
  tt.thrust_N = 19.6;
  EXPECT_EQ(check_content(tt, l), Rejection::kNone);
  msg::NavigationGoal g{};
  g.waypoint_count = 16;
  g.waypoint_tolerance_m = 0.5;
  EXPECT_EQ(check_content(g, l), Rejection::kNone);
  msg::ObstacleTrack tr{};
  tr.position_cov_m2 = {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01};
  EXPECT_EQ(check_content(tr, l), Rejection::kNone);
  msg::SensorReadings sr{};
  EXPECT_EQ(check_content(sr, l), Rejection::kNone);  // no fix: zeros
  sr.position_m = {kNaN, 0, 0};  // not read without a fix, and refused all the same
  EXPECT_EQ(check_content(sr, l), Rejection::kNotFinite);
}

TEST(InputCheck, NonFiniteValuesAreRefusedInEveryField) {
  const node::InputLimits l = limits();
  for (double bad : {kNaN, kInf, -kInf}) {
    msg::VehicleState vs = state_at(1);
    vs.velocity_m_s[2] = bad;
    EXPECT_EQ(check_content(vs, l), Rejection::kNotFinite);
    vs = state_at(1);
    vs.stamp.sim_time_s = bad;
    EXPECT_EQ(check_content(vs, l), Rejection::kNotFinite);
    msg::ObstacleTrack tr{};
    tr.velocity_cov_m2_s2[4] = bad;
    EXPECT_EQ(check_content(tr, l), Rejection::kNotFinite);
    msg::AttitudeSetpoint sp{};
    sp.force_N[0] = bad;
    EXPECT_EQ(check_content(sp, l), Rejection::kNotFinite);
    msg::ThrustTorque tt{};
    tt.torque_N_m[1] = bad;
    EXPECT_EQ(check_content(tt, l), Rejection::kNotFinite);
    msg::SensorReadings sr{};
    sr.has_fix = true;
    sr.euler_rad[2] = bad;
    EXPECT_EQ(check_content(sr, l), Rejection::kNotFinite);
    msg::NavigationGoal g{};
    g.waypoint_count = 2;
    g.waypoint_tolerance_m = 0.5;
    g.waypoints_m[5] = bad;  // the second waypoint's z
    EXPECT_EQ(check_content(g, l), Rejection::kNotFinite);
    g.waypoints_m[5] = 0.0;
    g.waypoints_m[6] = bad;  // beyond waypoint_count: not read, and refused all the same
    EXPECT_EQ(check_content(g, l), Rejection::kNotFinite);
  }
}

TEST(InputCheck, ValuesOutsideTheirBoundsAreRefused) {
  const node::InputLimits l = limits();
  msg::RotorCommand rc{};
  rc.rotor_speed_rad_s = {700, 700, 1213.01, 700};  // above omega_max
  EXPECT_EQ(check_content(rc, l), Rejection::kOutOfRange);
  rc.rotor_speed_rad_s = {700, -1300, 700, 700};
  EXPECT_EQ(check_content(rc, l), Rejection::kOutOfRange);
  msg::VehicleState vs = state_at(1);
  vs.euler_rad[1] = 3.2;  // pitch beyond pi
  EXPECT_EQ(check_content(vs, l), Rejection::kOutOfRange);
  vs.euler_rad = {0, 0, 40.0};  // yaw is unwrapped: any finite value
  EXPECT_EQ(check_content(vs, l), Rejection::kNone);
  msg::NavigationGoal g{};
  g.waypoint_tolerance_m = 0.5;
  for (std::uint32_t n : {0u, 17u, 40u, 100000u}) {  // the IDL's 1..16
    g.waypoint_count = n;
    EXPECT_EQ(check_content(g, l), Rejection::kOutOfRange) << n;
  }
  msg::ObstacleTrack tr{};
  tr.position_cov_m2[8] = -0.1;  // a negative variance
  EXPECT_EQ(check_content(tr, l), Rejection::kOutOfRange);
  msg::ThrustTorque tt{};
  tt.thrust_N = -1.0;
  EXPECT_EQ(check_content(tt, l), Rejection::kOutOfRange);
  // Unlimited rotors (the paper): the physical cap.
  node::InputLimits paper = l;
  paper.rotor_speed_max_rad_s = node::kRotorSpeedCap_rad_s;
  rc.rotor_speed_rad_s = {5000, -5000, 700, 700};
  EXPECT_EQ(check_content(rc, paper), Rejection::kNone);
  rc.rotor_speed_rad_s[0] = 2e5;
  EXPECT_EQ(check_content(rc, paper), Rejection::kOutOfRange);
}

TEST(InputCheck, StampsMoveForwardWithinTheWindow) {
  const node::InputLimits l = limits();  // 1 s = 1000 steps
  const msg::Provenance at = {500, 0.5, 0, 0};
  EXPECT_EQ(check_stamp(at, -1, -1, l), Rejection::kNone);    // a reader not yet run: any step
  EXPECT_EQ(check_stamp(at, 500, 499, l), Rejection::kNone);  // the same step again
  EXPECT_EQ(check_stamp(at, 501, 499, l), Rejection::kStampBackwards);
  EXPECT_EQ(check_stamp({1499, 0.5, 0, 0}, 499, 499, l), Rejection::kNone);  // at the edge
  EXPECT_EQ(check_stamp({1500, 0.5, 0, 0}, 499, 499, l), Rejection::kStampWindow);
  EXPECT_EQ(check_stamp({500, 1e9, 0, 0}, 499, 499, l), Rejection::kStampWindow);  // its time
  EXPECT_EQ(check_stamp({~std::uint64_t{0}, 0.5, 0, 0}, -1, -1, l), Rejection::kStampWindow);
  // A reader that cannot tell where the run is (restarted mid-flight): the run's end bounds it.
  node::InputLimits run = l;
  run.run_steps = 2000;
  EXPECT_EQ(check_stamp({3000, 3.0, 0, 0}, -1, -1, run), Rejection::kNone);
  EXPECT_EQ(check_stamp({3001, 0.0, 0, 0}, -1, -1, run), Rejection::kStampWindow);
  msg::VehicleState vs = state_at(2);
  vs.stamp.sim_time_s = -1.0;
  EXPECT_EQ(check_content(vs, l), Rejection::kStampWindow);
}

// The links of a node refuse before anything is delivered, and count per topic and reason.
TEST(InputCheck, NodeLinksDropAndCountWhatTheyRefuse) {
  const Scenario s = load_scenario(kDir + "/s1_real_vehicle.yaml", {"duration_s=1"});
  nodes::MixerNode mixer;
  mixer.configure(s);
  node::NodeLinks links(mixer, s);
  msg::ThrustTorque tt{};
  tt.thrust_N = 19.6;
  tt.stamp = {10, 0.01, 0, 0};
  EXPECT_EQ(links.accept(tt), Rejection::kNone);
  links.run({10, 0.01, false, 0, 0}, 0);
  tt.stamp = {9, 0.009, 0, 0};  // older than the accepted one
  EXPECT_EQ(links.accept(tt), Rejection::kStampBackwards);
  tt.stamp = {5000, 5.0, 0, 0};  // 5 s ahead of the mixer
  EXPECT_EQ(links.accept(tt), Rejection::kStampWindow);
  tt.stamp = {11, 0.011, 0, 0};
  tt.torque_N_m[0] = kNaN;
  EXPECT_EQ(links.accept(tt), Rejection::kNotFinite);
  tt.torque_N_m[0] = 0.0;
  EXPECT_EQ(links.accept(tt), Rejection::kNone);  // the refused did not move the stamp on
  const auto topic = static_cast<std::size_t>(bus::TopicId::kThrustTorque);
  EXPECT_EQ(links.rejected().count(topic, Rejection::kStampBackwards), 1);
  EXPECT_EQ(links.rejected().count(topic, Rejection::kStampWindow), 1);
  EXPECT_EQ(links.rejected().count(topic, Rejection::kNotFinite), 1);
  EXPECT_EQ(links.rejected().total(), 3);
  // Lockstep: a stamp past the step being assembled is a forgery, even inside the window, and
  // it does not move the stamp on either (the writer's own sample of step 12 still enters).
  tt.stamp = {355, 0.355, 0, 0};
  EXPECT_EQ(links.accept(tt, 12, 12), Rejection::kStampWindow);
  tt.stamp = {12, 0.012, 0, 0};
  EXPECT_EQ(links.accept(tt, 12, 12), Rejection::kNone);
  EXPECT_EQ(links.rejected().count(topic, Rejection::kStampWindow), 2);

  nodes::PositionNode position;
  position.configure(s);
  node::NodeLinks plinks(position, s);
  msg::NavigationGoal g{};
  g.waypoint_count = 100000;  // once crashed position_control
  EXPECT_EQ(plinks.accept(g), Rejection::kOutOfRange);
  EXPECT_EQ(plinks.rejected().count(static_cast<std::size_t>(bus::TopicId::kNavigationGoal),
                                    Rejection::kOutOfRange),
            1);
}

}  // namespace
}  // namespace blf
