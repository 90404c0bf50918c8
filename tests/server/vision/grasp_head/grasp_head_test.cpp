// The grasp head against the committed weights (models/grasp_head/grasp_head.json) and the hands
// tools/train_grasp_head.py wrote with their features and probabilities (fixture.json).
// Regenerate both together: /usr/bin/python3 tools/train_grasp_head.py --write-fixture
// tests/server/vision/grasp_head/fixture.json

#include "grasp_head.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <numeric>
#include <string>
#include <string_view>
#include <vector>

#include "error.h"
#include "grasp_taxonomy.h"
#include "temp_dir.h"

namespace {

using grasp::Error;
using grasp::ErrorCode;
using grasp::GraspHead;
using grasp::HandObservation;
using grasp::Point3;
using grasp::Probabilities;
using nlohmann::json;

// The parity the brief asks of the C++ port; float features and libm differences are ~1e-7.
constexpr double kParityTolerance = 1e-5;

const GraspHead& head() {
  static const GraspHead loaded = GraspHead::load(GRASP_HEAD_MODEL);
  return loaded;
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  return json::parse(in);
}

std::vector<Point3> points(const json& rows) {
  std::vector<Point3> out;
  for (const json& row : rows) out.push_back({row[0], row[1], row[2]});
  return out;
}

struct FixtureHand {
  std::string name;
  HandObservation hand;
  std::vector<double> features;
  Probabilities probabilities;
};

const std::vector<FixtureHand>& fixture() {
  static const std::vector<FixtureHand> hands = [] {
    std::vector<FixtureHand> out;
    const json file = read_json(GRASP_HEAD_FIXTURE);  // named: a range-for over a temporary's
                                                      // member would dangle
    for (const json& entry : file.at("hands")) {
      FixtureHand h;
      h.name = entry.at("name");
      h.hand.handedness = entry.at("handedness");
      h.hand.landmarks = points(entry.at("landmarks"));
      h.hand.world_landmarks = points(entry.at("world_landmarks"));
      h.features = entry.at("features").get<std::vector<double>>();
      h.probabilities = entry.at("probabilities").get<Probabilities>();
      out.push_back(std::move(h));
    }
    if (out.empty()) throw std::runtime_error("the fixture has no hands");
    return out;
  }();
  return hands;
}

const FixtureHand& fixture_hand(const std::string& name) {
  for (const FixtureHand& h : fixture()) {
    if (h.name == name) return h;
  }
  throw std::runtime_error("no fixture hand named " + name);
}

double mass(const Probabilities& p, std::initializer_list<std::string_view> ids) {
  const std::vector<std::string>& labels = head().labels();
  double sum = 0.0;
  for (std::string_view id : ids) {
    const auto it = std::find(labels.begin(), labels.end(), id);
    if (it == labels.end()) throw std::runtime_error("not a label: " + std::string(id));
    sum += p[static_cast<std::size_t>(it - labels.begin())];
  }
  return sum;
}

double p_of(const Probabilities& p, std::string_view id) { return mass(p, {id}); }

// The families the canonical poses should land in.
double cylinders(const Probabilities& p) {
  return mass(p, {"small_diameter", "medium_wrap", "adducted_thumb", "large_diameter"});
}
double pinches(const Probabilities& p) {
  return mass(p, {"tip_pinch", "inferior_pincer", "ring", "tripod", "quadpod", "prismatic_2_finger",
                  "prismatic_3_finger", "prismatic_4_finger", "palmar_pinch"});
}
double open_shapes(const Probabilities& p) {
  return mass(p, {"palmar", "adduction_grip", "parallel_extension", "extension_type"});
}

// A rigid motion with a mirror and a scale, as a different camera and the other hand would give.
std::vector<Point3> transformed(const std::vector<Point3>& in, double scale) {
  const double a = 0.7, b = -1.9, c = 2.4;  // Z-Y-X Euler angles
  const double r[3][3] = {{std::cos(a) * std::cos(b),
                           std::cos(a) * std::sin(b) * std::sin(c) - std::sin(a) * std::cos(c),
                           std::cos(a) * std::sin(b) * std::cos(c) + std::sin(a) * std::sin(c)},
                          {std::sin(a) * std::cos(b),
                           std::sin(a) * std::sin(b) * std::sin(c) + std::cos(a) * std::cos(c),
                           std::sin(a) * std::sin(b) * std::cos(c) - std::cos(a) * std::sin(c)},
                          {-std::sin(b), std::cos(b) * std::sin(c), std::cos(b) * std::cos(c)}};
  std::vector<Point3> out;
  for (const Point3& p : in) {
    const double v[3] = {-p.x, p.y, p.z};  // the mirror
    out.push_back({scale * (r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2]) + 11.0,
                   scale * (r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2]) - 3.0,
                   scale * (r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2]) + 0.5});
  }
  return out;
}

TEST(GraspHeadModel, LabelsAreTheTaxonomyInOrderUnderAUniformPrior) {
  const auto& taxonomy = grasp::grasp_taxonomy();
  ASSERT_EQ(head().labels().size(), taxonomy.size());
  for (std::size_t i = 0; i < taxonomy.size(); ++i) {
    EXPECT_EQ(head().labels()[i], taxonomy[i].id);
    EXPECT_NEAR(head().prior()[i], 1.0 / 33.0, 1e-12);
  }
  EXPECT_NE(head().description().find("affordance"), std::string::npos);
}

TEST(GraspHeadParity, FixtureCoversTheCanonicalPosesAndNoisyHands) {
  ASSERT_GE(fixture().size(), 8u);
  for (const char* name : {"flat_hand", "fist", "pinch"}) EXPECT_NO_THROW(fixture_hand(name));
}

TEST(GraspHeadParity, FeaturesMatchThePythonScript) {
  for (const FixtureHand& h : fixture()) {
    SCOPED_TRACE(h.name);
    const std::vector<float> features = head().features(h.hand);
    ASSERT_EQ(features.size(), h.features.size());
    for (std::size_t i = 0; i < features.size(); ++i) {
      EXPECT_NEAR(features[i], h.features[i], kParityTolerance) << "feature " << i;
    }
  }
}

TEST(GraspHeadParity, ProbabilitiesMatchThePythonScript) {
  for (const FixtureHand& h : fixture()) {
    SCOPED_TRACE(h.name);
    const Probabilities p = head().predict(h.hand);
    ASSERT_EQ(p.size(), h.probabilities.size());
    for (std::size_t g = 0; g < p.size(); ++g) {
      EXPECT_NEAR(p[g], h.probabilities[g], kParityTolerance) << head().labels()[g];
    }
  }
}

TEST(GraspHeadOutput, IsASoftDistributionThatRulesNothingOut) {
  for (const FixtureHand& h : fixture()) {
    SCOPED_TRACE(h.name);
    const Probabilities p = head().predict(h.hand);
    EXPECT_NEAR(std::accumulate(p.begin(), p.end(), 0.0), 1.0, 1e-9);
    EXPECT_LT(*std::max_element(p.begin(), p.end()), 0.9);
    // The prior floor: no type is vetoed before the affordance has its say.
    EXPECT_GT(*std::min_element(p.begin(), p.end()), 0.001);
  }
}

TEST(GraspHeadOutput, IgnoresRotationScaleMirrorAndTheHandednessLabel) {
  for (const FixtureHand& h : fixture()) {
    SCOPED_TRACE(h.name);
    HandObservation moved = h.hand;
    moved.world_landmarks = transformed(h.hand.world_landmarks, 1.7);
    moved.handedness = h.hand.handedness == "left" ? "right" : "left";
    const Probabilities before = head().predict(h.hand);
    const Probabilities after = head().predict(moved);
    for (std::size_t g = 0; g < before.size(); ++g) EXPECT_NEAR(after[g], before[g], 1e-9);
  }
}

TEST(GraspHeadOutput, FallsBackToImageLandmarksWhenWorldOnesAreMissingOrCollapsed) {
  for (const FixtureHand& h : fixture()) {
    SCOPED_TRACE(h.name);
    const Probabilities from_world = head().predict(h.hand);
    HandObservation missing = h.hand;
    missing.world_landmarks.clear();
    HandObservation collapsed = h.hand;
    collapsed.world_landmarks.assign(21, Point3{});
    // The fixture's image landmarks are the world ones at 900 px/m, so the features agree.
    for (const HandObservation* hand : {&missing, &collapsed}) {
      const Probabilities p = head().predict(*hand);
      for (std::size_t g = 0; g < p.size(); ++g) EXPECT_NEAR(p[g], from_world[g], 1e-9);
    }
  }
}

TEST(GraspHeadOutput, PrefersWorldLandmarksOverImageOnes) {
  // World landmarks of a fist with image landmarks of a flat hand: the world pose must win.
  HandObservation hand = fixture_hand("fist").hand;
  hand.landmarks = fixture_hand("flat_hand").hand.landmarks;
  const Probabilities p = head().predict(hand);
  const Probabilities fist = fixture_hand("fist").probabilities;
  for (std::size_t g = 0; g < p.size(); ++g) EXPECT_NEAR(p[g], fist[g], kParityTolerance);
}

TEST(GraspHeadOutput, RejectsAHandWithoutUsableLandmarks) {
  HandObservation hand = fixture_hand("fist").hand;
  hand.world_landmarks.resize(5);
  hand.landmarks.resize(5);
  try {
    head().predict(hand);
    FAIL() << "predicted from 5 landmarks";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("5 world and 5 image"), std::string::npos) << e.what();
  }
}

TEST(GraspHeadGroups, AFistGoesToTheSmallCylindersNotToPinches) {
  const Probabilities p = head().predict(fixture_hand("fist").hand);
  EXPECT_GT(cylinders(p), 0.5);
  EXPECT_GT(cylinders(p), 5.0 * pinches(p));
  // Flexion does tell cylinder sizes apart: a fist is a small diameter, not a large one.
  EXPECT_GT(p_of(p, "small_diameter"), 5.0 * p_of(p, "large_diameter"));
}

TEST(GraspHeadGroups, AFlatHandGoesToTheOpenShapes) {
  const Probabilities p = head().predict(fixture_hand("flat_hand").hand);
  EXPECT_GT(open_shapes(p), 0.5);
  EXPECT_GT(open_shapes(p), 5.0 * cylinders(p));
  EXPECT_GT(open_shapes(p), 5.0 * pinches(p));
}

TEST(GraspHeadGroups, APinchGoesToThePinches) {
  const Probabilities p = head().predict(fixture_hand("pinch").hand);
  EXPECT_GT(pinches(p), 0.4);
  EXPECT_GT(pinches(p), 3.0 * cylinders(p));
  EXPECT_GT(pinches(p), 3.0 * open_shapes(p));
}

TEST(GraspHeadGroups, TypesTheLandmarksCannotSplitShareTheirMassEqually) {
  // Within these the affordance alone decides; the head must not lean either way.
  const std::vector<std::vector<std::string_view>> groups = {
      {"medium_wrap", "adducted_thumb"},
      {"power_disk", "power_sphere", "precision_disk", "precision_sphere", "sphere_4_finger",
       "sphere_3_finger"},
      {"prismatic_4_finger", "prismatic_3_finger", "prismatic_2_finger"},
      {"tip_pinch", "inferior_pincer", "ring"},
  };
  for (const FixtureHand& h : fixture()) {
    SCOPED_TRACE(h.name);
    const Probabilities p = head().predict(h.hand);
    for (const auto& group : groups) {
      for (std::string_view id : group) EXPECT_NEAR(p_of(p, id), p_of(p, group[0]), 1e-12) << id;
    }
  }
}

TEST(GraspHeadGroups, SeparableTypesAreNotTiedToEachOther) {
  // The opposite of the test above: the canonical fist must prefer a small over a medium wrap,
  // or the head has collapsed the cylinders into one group.
  const Probabilities p = head().predict(fixture_hand("fist").hand);
  EXPECT_GT(p_of(p, "small_diameter"), 2.0 * p_of(p, "medium_wrap"));
}

// load() on a copy of the committed weights with one thing broken.
class GraspHeadLoad : public ::testing::Test {
 protected:
  // In a folder of this test's own (ctest runs the suite's tests in parallel), removed after it.
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = folder_.file(name + ".json");
    std::ofstream(path) << text;
    return path;
  }

  void expect_rejected(const std::function<void(json&)>& breakage, const std::string& needle) {
    json model = read_json(GRASP_HEAD_MODEL);
    breakage(model);
    const std::string path = write("broken", model.dump());
    try {
      GraspHead::load(path);
      ADD_FAILURE() << "loaded a file expected to fail with '" << needle << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      const std::string message = e.what();
      EXPECT_NE(message.find(path), std::string::npos) << message;
      EXPECT_NE(message.find(needle), std::string::npos) << message;
    }
  }

 private:
  grasp::test::TempDir folder_;
};

TEST_F(GraspHeadLoad, AnUnbrokenCopyLoads) {
  const std::string path = write("copy", read_json(GRASP_HEAD_MODEL).dump());
  EXPECT_EQ(GraspHead::load(path).labels().size(), 33u);
}

TEST_F(GraspHeadLoad, RejectsAMissingFile) {
  try {
    GraspHead::load("/nonexistent/grasp_head.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/grasp_head.json"), std::string::npos);
  }
}

TEST_F(GraspHeadLoad, RejectsTruncatedJson) {
  const std::string text = read_json(GRASP_HEAD_MODEL).dump();
  const std::string path = write("truncated", text.substr(0, text.size() / 2));
  try {
    GraspHead::load(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos) << e.what();
  }
}

TEST_F(GraspHeadLoad, RejectsAnUnknownLabel) {
  expect_rejected([](json& m) { m["labels"][3] = "bogus_grip"; }, "'bogus_grip' is not a grasp id");
}

TEST_F(GraspHeadLoad, RejectsADuplicateLabel) {
  expect_rejected([](json& m) { m["labels"][3] = m["labels"][2]; }, "appears twice");
}

TEST_F(GraspHeadLoad, RejectsAPriorThatIsNotADistribution) {
  expect_rejected([](json& m) { m["prior"][0] = 0.5; }, "'prior' sums to");
  expect_rejected([](json& m) { m["prior"].erase(0); }, "'prior' has 32 entries, expected 33");
}

TEST_F(GraspHeadLoad, RejectsFeaturesThisBuildDoesNotCompute) {
  expect_rejected([](json& m) { std::swap(m["feature_names"][0], m["feature_names"][1]); },
                  "feature 0 is 'index_pip_angle'");
  expect_rejected([](json& m) { m["feature_scale"][4] = 0.0; }, "'feature_scale' entries");
}

TEST_F(GraspHeadLoad, RejectsLayersThatDoNotChain) {
  expect_rejected([](json& m) { m["layers"][1]["bias"].erase(0); }, "layers[1].bias has 32");
  expect_rejected([](json& m) { m["layers"][1]["weights"][7].erase(0); }, "layers[1].weights[7]");
  expect_rejected([](json& m) { m["layers"][0]["activation"] = "gelu"; }, "'gelu'");
  expect_rejected([](json& m) { m["layers"][1]["weights"].erase(0); }, "layers[1].bias has 33");
}

TEST_F(GraspHeadLoad, RejectsABadTemperatureOrPriorMix) {
  expect_rejected([](json& m) { m["temperature"] = 0.0; }, "'temperature' must be > 0");
  expect_rejected([](json& m) { m["temperature"] = "warm"; }, "'temperature' must be a number");
  expect_rejected([](json& m) { m["prior_mix"] = 1.0; }, "'prior_mix' must be in [0, 1)");
  expect_rejected([](json& m) { m.erase("prior_mix"); }, "missing 'prior_mix'");
}

}  // namespace
