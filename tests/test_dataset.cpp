// Tests of inclination sets and TC positions (src/io/dataset.cpp, docs/csv.md).
#include <catch2/catch.hpp>

#include <sstream>
#include <string>
#include <vector>

#include "io/dataset.hpp"
#include "io/input_error.hpp"

using balcal::app::build_dataset;
using balcal::app::Dataset;
using balcal::app::DatasetOptions;
using balcal::app::find_in_set;
using balcal::app::InputError;
using balcal::app::TurntableData;
using balcal::app::TurntablePosition;

namespace {

TurntablePosition pos(double i, double t, double z = 1.0, int count = 1) {
  TurntablePosition p;
  p.inclination_deg = i;
  p.toolface_deg = t;
  p.mean_reading = Eigen::Vector3d(0, 0, z);
  p.reading_count = count;
  return p;
}

TurntableData data_of(std::vector<TurntablePosition> positions) {
  TurntableData d;
  d.source = "mem";
  d.positions = std::move(positions);
  d.row_count = static_cast<long>(d.positions.size());
  return d;
}

double toolface_of(const Dataset& ds, int index) {
  return ds.data.positions[static_cast<std::size_t>(index)].toolface_deg;
}

}  // namespace

TEST_CASE("dataset: the paper's five inclination sets and TC's positions") {
  // Reference inclinations jitter by a few thousandths around each set, as a turntable's do.
  const double kSets[] = {0.612, 1.206, 1.998, 3.006, 5.004};  // ascending on purpose
  const double kJitter[] = {-0.002, 0.0, 0.002};
  std::vector<TurntablePosition> p;
  p.push_back(pos(0.0, 0.0, 5.0, 4));  // z-up
  for (const double i : kSets)
    for (int k = 0; k <= 72; ++k) p.push_back(pos(i + kJitter[k % 3], 5.0 * k));
  p.push_back(pos(90.0, 0.004));          // x-up (within the position tolerance of 0°)
  p.push_back(pos(90.002, 90.0));         // y-up
  p.push_back(pos(0.01, 123.0, 3.0, 2));  // a second z-up, toolface meaningless
  p.push_back(pos(90.0, 180.0));          // x-down: an ordinary set at 90°
  p.push_back(pos(90.001, 270.0));        // y-down: the same set
  p.push_back(pos(180.0, 0.0));           // z-down: a set at 180°
  const int n_before = 1 + 5 * 73;

  const auto ds = build_dataset(data_of(p), DatasetOptions{});

  REQUIRE(ds.tc.x_up);
  CHECK(*ds.tc.x_up == n_before);
  REQUIRE(ds.tc.y_up);
  CHECK(*ds.tc.y_up == n_before + 1);
  CHECK(ds.tc.z_up == std::vector<int>{0, n_before + 2});
  const auto z = balcal::app::mean_z_up_reading(ds);
  REQUIRE(z);
  CHECK(z->z() == Approx((4 * 5.0 + 2 * 3.0) / 6.0).epsilon(1e-15));

  REQUIRE(ds.sets.size() == 7);
  CHECK(ds.sets[0].inclination_deg == 180.0);
  CHECK(ds.sets[0].positions == std::vector<int>{n_before + 5});
  CHECK(ds.sets[1].inclination_deg == Approx(90.0005).epsilon(1e-15));
  CHECK(ds.sets[1].positions == std::vector<int>{n_before + 3, n_before + 4});
  const double kExpected[] = {5.004, 3.006, 1.998, 1.206, 0.612};
  for (int s = 0; s < 5; ++s) {
    const auto& set = ds.sets[static_cast<std::size_t>(s + 2)];
    INFO("set " << s);
    // 73 positions: the jitter is −0.002, 0, +0.002 cyclically, 25 + 24 + 24 of them.
    CHECK(set.inclination_deg ==
          Approx(kExpected[s] + (-25 * 0.002 + 24 * 0.002) / 73).epsilon(1e-13));
    REQUIRE(set.positions.size() == 73);
    // Toolface order, wrapped to [0°, 360°): 0°, 360°, 5°, 10°, ..., 355°.
    CHECK(toolface_of(ds, set.positions[0]) == 0.0);
    CHECK(toolface_of(ds, set.positions[1]) == 360.0);
    for (int k = 2; k < 73; ++k)
      CHECK(toolface_of(ds, set.positions[static_cast<std::size_t>(k)]) == 5.0 * (k - 1));
    for (const int i : set.positions)
      CHECK(std::abs(ds.data.positions[static_cast<std::size_t>(i)].inclination_deg -
                     kExpected[s]) < 0.0021);
  }

  // find_in_set at 0° and 360° both give the 0° position (nearest, first in toolface order on a
  // tie).
  const auto& set = ds.sets[2];
  const int at0 = set.positions[0];
  CHECK(find_in_set(ds, set, 0.0, 0.01) == at0);
  CHECK(find_in_set(ds, set, 360.0, 0.01) == at0);
  CHECK(find_in_set(ds, set, 720.0, 0.01) == at0);
  CHECK(find_in_set(ds, set, -0.005, 0.01) == at0);
  CHECK(find_in_set(ds, set, 45.0, 0.01) == set.positions[10]);
  CHECK(toolface_of(ds, *find_in_set(ds, set, 225.0, 0.01)) == 225.0);
  CHECK_FALSE(find_in_set(ds, set, 2.5, 0.01));
  CHECK(find_in_set(ds, set, 2.5, 2.5) == at0);  // 0° and 5° tie: first in toolface order
}

TEST_CASE("dataset: find_in_set returns the nearest across 0/360") {
  const auto ds = build_dataset(
      data_of({pos(2, 0.004), pos(2, 359.998), pos(2, 720.0), pos(2, 90)}), DatasetOptions{});
  REQUIRE(ds.sets.size() == 1);
  const auto& set = ds.sets[0];
  // Toolface order: 720° (≡ 0°), 0.004°, 90°, 359.998°.
  CHECK(set.positions == std::vector<int>{2, 0, 3, 1});
  CHECK(find_in_set(ds, set, 0.0, 0.01) == 2);      // 720° is exactly 0°
  CHECK(find_in_set(ds, set, 359.997, 0.01) == 1);  // 359.998° is 0.001° away
  CHECK(find_in_set(ds, set, 0.003, 0.01) == 0);
  // Clear of the tolerance's edge: 90.01 − 90 is 0.010000000000005 in floating point.
  CHECK(find_in_set(ds, set, 90.009, 0.01) == 3);
  CHECK(find_in_set(ds, set, 89.991, 0.01) == 3);
  CHECK_FALSE(find_in_set(ds, set, 90.011, 0.01));
}

TEST_CASE("dataset: close toolfaces with different exact values are kept apart") {
  const auto ds = build_dataset(data_of({pos(3, 45.0), pos(3, 45.005), pos(3, 0), pos(3, 360)}),
                                DatasetOptions{});
  REQUIRE(ds.sets.size() == 1);
  CHECK(ds.sets[0].positions == std::vector<int>{2, 3, 0, 1});
}

TEST_CASE("dataset: sets cluster by the gap between sorted inclinations") {
  // Gaps of 0.04 chain into one set; a gap of 0.06 (> 0.05) starts a new one.
  const auto ds = build_dataset(data_of({pos(1.00, 0), pos(1.08, 0), pos(1.04, 0), pos(1.14, 0)}),
                                DatasetOptions{});
  REQUIRE(ds.sets.size() == 2);
  CHECK(ds.sets[0].inclination_deg == 1.14);
  CHECK(ds.sets[0].positions == std::vector<int>{3});
  CHECK(ds.sets[1].inclination_deg == Approx(1.04).epsilon(1e-15));
  CHECK(ds.sets[1].positions.size() == 3);

  DatasetOptions tight;
  tight.set_tolerance_deg = 0.03;
  CHECK(build_dataset(data_of({pos(1.00, 0), pos(1.08, 0), pos(1.04, 0), pos(1.14, 0)}), tight)
            .sets.size() == 4);
}

TEST_CASE("dataset: TC positions respect both tolerances") {
  std::vector<TurntablePosition> p{
      pos(90.04, 359.995),  // x-up: within 0.05° of 90°, within 0.01° of 0° across 360°
      pos(90.0, 90.02),     // not y-up: toolface 0.02° off
      pos(0.05, 17.0),      // z-up: exactly at the set tolerance
      pos(0.06, 0.0),       // not z-up: an ordinary set
      pos(89.9, 90.0),      // not y-up: inclination 0.1° off
  };
  const auto ds = build_dataset(data_of(p), DatasetOptions{});
  CHECK(ds.tc.x_up == 0);
  CHECK_FALSE(ds.tc.y_up);
  CHECK(ds.tc.z_up == std::vector<int>{2});
  REQUIRE(ds.sets.size() == 3);
  CHECK(ds.sets[0].positions == std::vector<int>{1});
  CHECK(ds.sets[1].positions == std::vector<int>{4});
  CHECK(ds.sets[2].positions == std::vector<int>{3});
}

TEST_CASE("dataset: of several x-up candidates the nearest is x-up, the others form a set") {
  const auto ds = build_dataset(
      data_of({pos(90, 360.0), pos(90, 0.0), pos(90, 0.008), pos(90, 90)}), DatasetOptions{});
  CHECK(ds.tc.x_up == 0);  // 360° and 0° tie at distance 0: first in the file
  CHECK(ds.tc.y_up == 3);
  REQUIRE(ds.sets.size() == 1);
  CHECK(ds.sets[0].inclination_deg == 90.0);
  CHECK(ds.sets[0].positions == std::vector<int>{1, 2});
  CHECK_FALSE(balcal::app::mean_z_up_reading(ds));
}

TEST_CASE("dataset: a file without TC positions, read from CSV") {
  std::istringstream in(
      "inclination_deg,toolface_deg,ax,ay,az\n"
      "1.998,15,1,2,3\n1.998,45,1,2,3\n1.998,15,3,4,5\n0.612,15,1,1,1\n");
  const auto ds = build_dataset(balcal::app::read_turntable_csv(in, "x.csv"), DatasetOptions{});
  CHECK(ds.data.source == "x.csv");
  CHECK_FALSE(ds.tc.x_up);
  CHECK_FALSE(ds.tc.y_up);
  CHECK(ds.tc.z_up.empty());
  REQUIRE(ds.sets.size() == 2);
  CHECK(ds.sets[0].inclination_deg == 1.998);
  CHECK(ds.sets[0].positions == std::vector<int>{0, 1});
  CHECK(ds.data.positions[0].mean_reading.x() == 2.0);
  CHECK(ds.sets[1].inclination_deg == 0.612);
}

TEST_CASE("dataset: bad tolerances are input errors") {
  DatasetOptions o;
  o.set_tolerance_deg = -1;
  CHECK_THROWS_WITH(build_dataset(data_of({pos(1, 0)}), o),
                    "set_tolerance_deg: must be a finite number >= 0, got -1");
  o.set_tolerance_deg = 0.05;
  o.position_tolerance_deg = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(build_dataset(data_of({pos(1, 0)}), o), InputError);
}
