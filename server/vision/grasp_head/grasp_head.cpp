#include "grasp_head.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "error.h"
#include "grasp_taxonomy.h"

namespace grasp {
namespace {

using nlohmann::json;

constexpr std::size_t kLandmarkCount = 21;

// In the order tools/train_grasp_head.py computes them; load() requires the file to list the
// same names, so a script and a build that disagree on a feature fail loudly, not quietly.
const std::vector<std::string>& feature_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    const std::array<const char*, 4> fingers = {"index", "middle", "ring", "pinky"};
    for (const char* f : fingers) {
      for (const char* joint : {"mcp", "pip", "dip"}) {
        n.push_back(std::string(f) + "_" + joint + "_angle");
      }
    }
    n.insert(n.end(), {"thumb_cmc_angle", "thumb_mcp_angle", "thumb_ip_angle"});
    for (const char* f : fingers) n.push_back(std::string("thumb_tip_to_") + f + "_tip");
    for (const char* f : fingers) n.push_back(std::string(f) + "_tip_to_wrist");
    for (const char* f : fingers) n.push_back(std::string(f) + "_tip_palm_height");
    n.insert(n.end(),
             {"spread_index_middle", "spread_middle_ring", "spread_ring_pinky",
              "tip_gap_index_middle", "tip_gap_middle_ring", "tip_gap_ring_pinky",
              "thumb_tip_to_index_mcp", "thumb_tip_to_index_pip", "thumb_tip_to_index_dip",
              "thumb_tip_palm_height", "thumb_metacarpal_palmar", "thumb_index_metacarpal_angle"});
    return n;
  }();
  return names;
}

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
};

Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 operator*(const Vec3& a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
Vec3 unit(const Vec3& a) { return a * (1.0 / std::max(norm(a), 1e-12)); }
Vec3 in_plane(const Vec3& v, const Vec3& normal) { return v - normal * dot(v, normal); }
// atan2 of |a x b| and a.b stays accurate near 0 and pi, where acos of a cosine does not.
double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(norm(cross(a, b)), dot(a, b));
}

using Hand = std::array<Vec3, kLandmarkCount>;

double palm_size(const Hand& p) {
  return (norm(p[5] - p[0]) + norm(p[9] - p[0]) + norm(p[13] - p[0]) + norm(p[17] - p[0])) / 4.0;
}

// Usable when there are 21 finite points whose palm has a size and spans a plane; a collapsed
// palm would make every ratio and the palm normal meaningless.
std::optional<Hand> usable_hand(const std::vector<Point3>& points) {
  if (points.size() != kLandmarkCount) return std::nullopt;
  Hand hand;
  for (std::size_t i = 0; i < kLandmarkCount; ++i) {
    const Point3& p = points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return std::nullopt;
    hand[i] = {p.x, p.y, p.z};
  }
  const double size = palm_size(hand);
  if (!(size > 0.0)) return std::nullopt;
  const double area = norm(cross(hand[5] - hand[0], hand[17] - hand[0]));
  if (!(area > 1e-6 * size * size)) return std::nullopt;
  return hand;
}

// World landmarks are metric and hand-centred, so their angles are the hand's own; image
// landmarks mix pixel x, y with a depth the model guesses on roughly the x scale, which is worse
// but still usable (the features are scale-free) when the world output is missing or collapsed.
Hand choose_landmarks(const HandObservation& hand) {
  if (auto world = usable_hand(hand.world_landmarks)) return *world;
  if (auto image = usable_hand(hand.landmarks)) return *image;
  throw Error(ErrorCode::kInvalidInput,
              "grasp head: the hand has no usable landmarks (needs 21 finite points with a "
              "non-degenerate palm; got " +
                  std::to_string(hand.world_landmarks.size()) + " world and " +
                  std::to_string(hand.landmarks.size()) + " image landmarks)");
}

// The same formulas as features() in tools/train_grasp_head.py, in the same order. Only angles,
// distance ratios and |dot| with the palm normal: rotation, scale and a mirror (which only flips
// the normal's sign) leave them unchanged, so the handedness label is never needed.
std::vector<double> hand_features(const Hand& p) {
  const double s = palm_size(p);
  const Vec3 normal = unit(cross(p[5] - p[0], p[17] - p[0]));
  std::vector<double> out;
  out.reserve(feature_names().size());
  const std::array<std::array<int, 4>, 4> fingers = {
      {{5, 6, 7, 8}, {9, 10, 11, 12}, {13, 14, 15, 16}, {17, 18, 19, 20}}};
  for (const auto& [m, q, d, t] : fingers) {
    out.push_back(angle_between(p[m] - p[0], p[q] - p[m]));
    out.push_back(angle_between(p[q] - p[m], p[d] - p[q]));
    out.push_back(angle_between(p[d] - p[q], p[t] - p[d]));
  }
  out.push_back(angle_between(p[1] - p[0], p[2] - p[1]));
  out.push_back(angle_between(p[2] - p[1], p[3] - p[2]));
  out.push_back(angle_between(p[3] - p[2], p[4] - p[3]));
  const std::array<int, 4> tips = {8, 12, 16, 20};
  for (int t : tips) out.push_back(norm(p[4] - p[t]) / s);
  for (int t : tips) out.push_back(norm(p[t] - p[0]) / s);
  for (int t : tips) out.push_back(std::abs(dot(p[t] - p[0], normal)) / s);
  // In the palm plane, so one finger flexing more than its neighbour is not read as spread.
  for (auto [a, b] : std::array<std::pair<int, int>, 3>{{{5, 9}, {9, 13}, {13, 17}}}) {
    out.push_back(
        angle_between(in_plane(p[a + 1] - p[a], normal), in_plane(p[b + 1] - p[b], normal)));
  }
  for (auto [a, b] : std::array<std::pair<int, int>, 3>{{{8, 12}, {12, 16}, {16, 20}}}) {
    out.push_back(norm(p[a] - p[b]) / s);
  }
  for (int j : {5, 6, 7}) out.push_back(norm(p[4] - p[j]) / s);
  out.push_back(std::abs(dot(p[4] - p[0], normal)) / s);
  out.push_back(std::abs(dot(unit(p[2] - p[1]), normal)));
  out.push_back(angle_between(p[2] - p[1], p[5] - p[0]));
  return out;
}

// Validation of the weights file: every failure names the file and the field.
class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(ErrorCode::kInvalidInput, "grasp head '" + path_ + "': " + what);
  }

  const json& field(const json& object, const std::string& name) const {
    auto it = object.find(name);
    if (it == object.end()) fail("missing '" + name + "'");
    return *it;
  }

  std::string text(const json& value, const std::string& what) const {
    if (!value.is_string()) fail(what + " must be a string");
    return value.get<std::string>();
  }

  double number(const json& value, const std::string& what) const {
    if (!value.is_number()) fail(what + " must be a number");
    const double x = value.get<double>();
    if (!std::isfinite(x)) fail(what + " must be finite");
    return x;
  }

  std::vector<double> numbers(const json& value, const std::string& what,
                              std::size_t expected) const {
    if (!value.is_array()) fail(what + " must be a list of numbers");
    if (value.size() != expected) {
      fail(what + " has " + std::to_string(value.size()) + " entries, expected " +
           std::to_string(expected));
    }
    std::vector<double> out;
    out.reserve(value.size());
    for (std::size_t i = 0; i < value.size(); ++i) {
      out.push_back(number(value[i], what + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

 private:
  std::string path_;
};

json parse_file(const std::string& path, const Reader& reader) {
  std::ifstream in(path);
  if (!in) reader.fail("cannot open the file");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    reader.fail(std::string("not valid JSON: ") + e.what());
  }
}

// The labels: grasp ids, each once.
std::vector<std::string> read_labels(const Reader& r, const json& root) {
  const json& labels = r.field(root, "labels");
  if (!labels.is_array() || labels.empty()) r.fail("'labels' must be a non-empty list of ids");
  std::vector<std::string> out;
  std::set<std::string> seen;
  for (const json& label : labels) {
    const std::string id = r.text(label, "each label");
    const GraspType* type = find_grasp_type(id);
    if (type == nullptr || type->id != id) r.fail("label '" + id + "' is not a grasp id");
    if (!seen.insert(id).second) r.fail("label '" + id + "' appears twice");
    out.push_back(id);
  }
  return out;
}

// The prior over `labels` entries: each above zero, summing to 1.
std::vector<double> read_prior(const Reader& r, const json& root, std::size_t labels) {
  std::vector<double> prior = r.numbers(r.field(root, "prior"), "'prior'", labels);
  double total = 0.0;
  for (double p : prior) {
    if (!(p > 0.0)) r.fail("'prior' entries must be > 0");
    total += p;
  }
  if (std::abs(total - 1.0) > 1e-6) r.fail("'prior' sums to " + std::to_string(total) + ", not 1");
  return prior;
}

// The file must name the features this build computes, in its order.
void check_feature_names(const Reader& r, const json& root) {
  const json& names = r.field(root, "feature_names");
  const std::vector<std::string>& expected = feature_names();
  if (!names.is_array() || names.size() != expected.size()) {
    r.fail("'feature_names' must list the " + std::to_string(expected.size()) +
           " features this build computes");
  }
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (r.text(names[i], "each feature name") != expected[i]) {
      r.fail("feature " + std::to_string(i) + " is '" + names[i].get<std::string>() +
             "' but this build computes '" + expected[i] + "' there");
    }
  }
}

}  // namespace

GraspHead GraspHead::load(const std::string& path) {
  const Reader r(path);
  const json root = parse_file(path, r);
  if (!root.is_object()) r.fail("the top level must be an object");
  if (r.text(r.field(root, "format"), "'format'") != "grasp_head") {
    r.fail("'format' must be \"grasp_head\"");
  }

  GraspHead head;
  head.version_ = r.text(r.field(root, "version"), "'version'");
  if (head.version_.empty()) r.fail("'version' is empty");
  head.description_ = r.text(r.field(root, "description"), "'description'");

  head.labels_ = read_labels(r, root);
  head.prior_ = read_prior(r, root, head.labels_.size());
  check_feature_names(r, root);
  const std::vector<std::string>& expected = feature_names();
  head.feature_mean_ = r.numbers(r.field(root, "feature_mean"), "'feature_mean'", expected.size());
  head.feature_scale_ =
      r.numbers(r.field(root, "feature_scale"), "'feature_scale'", expected.size());
  for (double s : head.feature_scale_) {
    if (!(s > 0.0)) r.fail("'feature_scale' entries must be > 0");
  }

  const json& layers = r.field(root, "layers");
  if (!layers.is_array() || layers.empty()) r.fail("'layers' must be a non-empty list");
  std::size_t inputs = expected.size();
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const std::string where = "layers[" + std::to_string(l) + "]";
    const json& spec = layers[l];
    if (!spec.is_object()) r.fail(where + " must be an object");
    Layer layer;
    const std::string activation = r.text(r.field(spec, "activation"), where + ".activation");
    if (activation == "tanh") {
      layer.activation = Activation::kTanh;
    } else if (activation == "linear") {
      layer.activation = Activation::kLinear;
    } else {
      r.fail(where + ".activation '" + activation + "' is not \"tanh\" or \"linear\"");
    }
    const json& rows = r.field(spec, "weights");
    if (!rows.is_array() || rows.empty()) r.fail(where + ".weights must be a non-empty matrix");
    layer.inputs = inputs;
    layer.outputs = rows.size();
    for (std::size_t o = 0; o < rows.size(); ++o) {
      const std::vector<double> row =
          r.numbers(rows[o], where + ".weights[" + std::to_string(o) + "]", inputs);
      layer.weights.insert(layer.weights.end(), row.begin(), row.end());
    }
    layer.bias = r.numbers(r.field(spec, "bias"), where + ".bias", layer.outputs);
    inputs = layer.outputs;
    head.layers_.push_back(std::move(layer));
  }
  if (inputs != head.labels_.size()) {
    r.fail("the last layer has " + std::to_string(inputs) + " outputs but there are " +
           std::to_string(head.labels_.size()) + " labels");
  }

  head.temperature_ = r.number(r.field(root, "temperature"), "'temperature'");
  if (!(head.temperature_ > 0.0)) r.fail("'temperature' must be > 0");
  head.prior_mix_ = r.number(r.field(root, "prior_mix"), "'prior_mix'");
  if (!(head.prior_mix_ >= 0.0 && head.prior_mix_ < 1.0)) r.fail("'prior_mix' must be in [0, 1)");
  return head;
}

const std::vector<std::string>& GraspHead::labels() const { return labels_; }

const Probabilities& GraspHead::prior() const { return prior_; }

std::string GraspHead::description() const { return description_; }

std::vector<float> GraspHead::features(const HandObservation& hand) const {
  const std::vector<double> values = hand_features(choose_landmarks(hand));
  return {values.begin(), values.end()};
}

Probabilities GraspHead::predict(const HandObservation& hand) const {
  // Doubles throughout, as the script computes its fixture; features() rounds to float only for
  // callers that store them.
  std::vector<double> h = hand_features(choose_landmarks(hand));
  for (std::size_t i = 0; i < h.size(); ++i) h[i] = (h[i] - feature_mean_[i]) / feature_scale_[i];
  for (const Layer& layer : layers_) {
    std::vector<double> next(layer.outputs);
    for (std::size_t o = 0; o < layer.outputs; ++o) {
      const double* w = &layer.weights[o * layer.inputs];
      double sum = 0.0;
      for (std::size_t i = 0; i < layer.inputs; ++i) sum += w[i] * h[i];
      sum += layer.bias[o];
      next[o] = layer.activation == Activation::kTanh ? std::tanh(sum) : sum;
    }
    h = std::move(next);
  }
  const double top = *std::max_element(h.begin(), h.end());
  double total = 0.0;
  for (double& z : h) {
    z = std::exp((z - top) / temperature_);
    total += z;
  }
  Probabilities p(h.size());
  for (std::size_t g = 0; g < h.size(); ++g) {
    p[g] = (1.0 - prior_mix_) * h[g] / total + prior_mix_ * prior_[g];
  }
  return p;
}

}  // namespace grasp
