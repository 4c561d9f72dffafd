// The manifest of idl/blf_msgs.idl as the executors and the fault links see it.
#include "node/topology.hpp"

#include <gtest/gtest.h>

namespace blf {
namespace {

TEST(Topology, StandardManifestHasTheFlightNodesAndTheClock) {
  const Topology& t = Topology::standard();
  EXPECT_EQ(t.flight_nodes(),
            (std::vector<std::string>{"plant_sim", "state_estimator", "perception",
                                      "position_control", "attitude_control", "mixer"}));
  EXPECT_EQ(t.node("state_estimator")->when, "estimator.enabled");
  EXPECT_EQ(t.node("mixer")->when, "");
  ASSERT_NE(t.node("plant_sim"), nullptr);
  EXPECT_EQ(t.node("plant_sim")->role, topology::Role::kClock);
  EXPECT_EQ(t.node("recorder")->role, topology::Role::kTool);
  EXPECT_EQ(t.node(std::uint8_t{3})->name, "attitude_control");  // ServiceStatus.service
  EXPECT_STREQ(t.name_of(200), "unknown");
}

TEST(Topology, LinksAreEveryNamedWriterReaderPair) {
  std::vector<std::string> got;
  for (const LinkDecl& l : Topology::standard().links()) got.push_back(l.topic + ">" + l.reader);
  EXPECT_EQ(got, (std::vector<std::string>{
                     "VehicleState>position_control", "VehicleState>attitude_control",
                     "SensorReadings>state_estimator", "StateEstimate>position_control",
                     "StateEstimate>attitude_control", "ObstacleTruth>perception",
                     "ObstacleTrack>position_control", "NavigationGoal>position_control",
                     "AttitudeSetpoint>attitude_control", "ThrustTorque>mixer",
                     "RotorCommand>plant_sim"}));
}

TEST(Topology, ReadersAmongCountsOnlyRunningConsumers) {
  const Topology& t = Topology::standard();
  const std::vector<std::string> paper = {"plant_sim", "perception", "position_control",
                                          "attitude_control", "mixer"};
  EXPECT_EQ(t.readers_among("VehicleState", paper), 2);
  // With the state estimator flying, StateEstimate replaces VehicleState for the controllers.
  EXPECT_EQ(t.readers_among("VehicleState", t.flight_nodes()), 0);
  EXPECT_EQ(t.readers_among("StateEstimate", t.flight_nodes()), 2);
  EXPECT_EQ(t.readers_among("SensorReadings", t.flight_nodes()), 1);
  // What a flight writes: SensorReadings only to a flying estimator; diagnostics always.
  EXPECT_FALSE(t.written_among("SensorReadings", paper));
  EXPECT_FALSE(t.written_among("StateEstimate", paper));
  EXPECT_TRUE(t.written_among("SensorReadings", t.flight_nodes()));
  EXPECT_TRUE(t.written_among("ControllerDiagnostics", paper));
  EXPECT_FALSE(t.written_among("BarrierClearance", paper));  // writer=*: when it appears
  EXPECT_EQ(t.readers_among("VehicleState", {"plant_sim", "attitude_control"}), 1);
  EXPECT_EQ(t.readers_among("ControllerDiagnostics", t.flight_nodes()), 0);
  EXPECT_EQ(t.readers_among("ServiceStatus", {"mixer", "perception"}), 2);  // readers=*
  EXPECT_TRUE(t.writes("mixer", "RotorCommand"));
  EXPECT_FALSE(t.writes("mixer", "VehicleState"));
  EXPECT_TRUE(t.writes("anything", "BarrierClearance"));  // writer=*
}

TEST(Topology, AddedNodeReadsWhatItDeclares) {
  Topology t = Topology::standard();
  t.add_node({"barrier_monitor", 7, topology::Role::kNode}, {"VehicleState", "ObstacleTrack"});
  EXPECT_TRUE(t.reads("barrier_monitor", "VehicleState"));
  EXPECT_EQ(t.inputs_of("barrier_monitor"),
            (std::vector<std::string>{"VehicleState", "ObstacleTrack"}));
  EXPECT_THROW(t.add_node({"barrier_monitor", 8, topology::Role::kNode}), std::invalid_argument);
  EXPECT_THROW(t.add_node({"other", 7, topology::Role::kNode}), std::invalid_argument);
  EXPECT_THROW(t.add_node({"x", 9, topology::Role::kNode}, {"NoSuchTopic"}), std::invalid_argument);
  EXPECT_FALSE(Topology::standard().reads("barrier_monitor", "VehicleState"));  // a copy
}

}  // namespace
}  // namespace blf
