#include "oip_codec.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <iomanip>
#include <numeric>
#include <set>
#include <sstream>

#include "base64.h"
#include "error.h"

namespace grasp::api {
namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& message) {
  throw Error(ErrorCode::kInvalidInput, message);
}

void append_le32(std::string& out, std::uint32_t value) {
  for (int shift = 0; shift < 32; shift += 8) out.push_back(static_cast<char>(value >> shift));
}

std::uint32_t read_le32(std::string_view data, std::size_t at) {
  std::uint32_t value = 0;
  for (int i = 3; i >= 0; --i) {
    value = (value << 8) | static_cast<unsigned char>(data[at + static_cast<std::size_t>(i)]);
  }
  return value;
}

// Nested or flat JSON data, flattened in row-major order.
void flatten(const json& data, std::vector<std::string>& out, const std::string& input) {
  if (data.is_array()) {
    for (const auto& item : data) flatten(item, out, input);
  } else if (data.is_string()) {
    out.push_back(data.get<std::string>());
  } else {
    bad("input " + input + " is BYTES: its data must be strings");
  }
}

std::size_t element_count(const json& shape, const std::string& input) {
  if (!shape.is_array()) bad("input " + input + " needs \"shape\": a list of sizes");
  // Far above any batch the server takes, and low enough that the product cannot wrap around
  // (4294967296 x 4294967296 would otherwise say 0).
  constexpr std::size_t kMaxElements = 1u << 20;
  std::size_t count = 1;
  for (const auto& size : shape) {
    if (!size.is_number_integer() || size.get<long long>() < 0) {
      bad("input " + input + ": the shape's sizes must be whole numbers >= 0");
    }
    const auto n = static_cast<unsigned long long>(size.get<long long>());
    if (n > kMaxElements || (count != 0 && n > kMaxElements / count)) {
      bad("input " + input + ": its shape asks for more than " + std::to_string(kMaxElements) +
          " elements");
    }
    count *= static_cast<std::size_t>(n);
  }
  return count;
}

// The elements of one BYTES input: binary tensor data taken from `binary` at `cursor`, or the
// JSON "data". A shape of more than `most` elements (images, or names, one per image) is refused
// before any is read.
std::vector<std::string> input_elements(const json& input, const std::string& name,
                                        std::string_view binary, std::size_t& cursor,
                                        std::size_t most) {
  if (!input.contains("datatype") || input["datatype"] != "BYTES") {
    bad("input " + name + " must have \"datatype\": \"BYTES\"");
  }
  const std::size_t expected = element_count(input.value("shape", json()), name);
  if (expected > most) {
    bad("input " + name + ": its shape asks for " + std::to_string(expected) +
        " elements; at most " + std::to_string(most) + " images per request, and one name each");
  }
  std::vector<std::string> elements;
  const json parameters = input.value("parameters", json::object());
  if (!parameters.is_object()) bad("input " + name + ": \"parameters\" must be an object");
  if (parameters.contains("binary_data_size")) {
    const json& size = parameters["binary_data_size"];
    if (!size.is_number_integer() || size.get<long long>() < 0) {
      bad("input " + name + ": binary_data_size must be a whole number of bytes");
    }
    const auto length = static_cast<std::size_t>(size.get<long long>());
    if (length > binary.size() - cursor) {
      bad("input " + name + " declares " + std::to_string(length) + " bytes of binary data but " +
          std::to_string(binary.size() - cursor) +
          " remain after the JSON header (is Inference-Header-Content-Length right?)");
    }
    if (input.contains("data")) bad("input " + name + " has both binary data and \"data\"");
    elements = decode_oip_bytes(binary.substr(cursor, length), expected);
    cursor += length;
  } else {
    if (!input.contains("data")) bad("input " + name + " needs \"data\" or binary_data_size");
    flatten(input["data"], elements, name);
  }
  if (elements.size() > expected) {
    bad("input " + name + " has more elements than its shape's " + std::to_string(expected));
  }
  if (elements.size() < expected) {
    bad("input " + name + " has " + std::to_string(elements.size()) +
        " elements but its shape says " + std::to_string(expected));
  }
  return elements;
}

std::vector<OipRequestedOutput> requested_outputs(const json& request) {
  const json parameters = request.value("parameters", json::object());
  if (!parameters.is_object()) bad("\"parameters\" must be an object");
  const json binary_default = parameters.value("binary_data_output", json(false));
  if (!binary_default.is_boolean()) bad("binary_data_output must be true or false");
  std::vector<OipRequestedOutput> out;
  if (!request.contains("outputs")) {
    for (const char* name : kOipOutputs) {
      out.push_back({name, 0, binary_default.get<bool>()});
    }
    return out;
  }
  if (!request["outputs"].is_array()) bad("\"outputs\" must be a list");
  std::set<std::string> seen;
  for (const auto& item : request["outputs"]) {
    if (!item.is_object() || !item.contains("name") || !item["name"].is_string()) {
      bad("each requested output needs a \"name\"");
    }
    OipRequestedOutput one;
    one.name = item["name"].get<std::string>();
    if (std::find(std::begin(kOipOutputs), std::end(kOipOutputs), one.name) ==
        std::end(kOipOutputs)) {
      bad("unknown output '" + one.name + "' (the outputs are FUSED, CLASSIFIER, AFFORDANCE)");
    }
    if (!seen.insert(one.name).second) bad("output " + one.name + " is requested twice");
    const json p = item.value("parameters", json::object());
    if (!p.is_object()) bad("output " + one.name + ": \"parameters\" must be an object");
    if (p.contains("classification")) {
      if (!p["classification"].is_number_integer() || p["classification"].get<long long>() < 1) {
        bad("output " + one.name + ": classification must be a whole number >= 1");
      }
      one.classification = static_cast<std::size_t>(p["classification"].get<long long>());
    }
    const json binary = p.value("binary_data", binary_default);
    if (!binary.is_boolean()) bad("output " + one.name + ": binary_data must be true or false");
    one.binary = binary.get<bool>();
    out.push_back(one);
  }
  return out;
}

const Probabilities& tensor_of(const Recognition& r, const std::string& output) {
  if (output == "FUSED") return r.fused;
  if (output == "CLASSIFIER") return r.classifier;
  return r.affordance;
}

std::string format_value(double value) {
  std::ostringstream out;
  out << std::setprecision(6) << static_cast<float>(value);
  return out.str();
}

// The top k of one row as "value:index:label", highest first (ties by index).
std::vector<std::string> classify(const Probabilities& row, const std::vector<std::string>& labels,
                                  std::size_t k) {
  std::vector<std::size_t> order(row.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return row[a] > row[b]; });
  order.resize(std::min(k, order.size()));
  std::vector<std::string> out;
  for (std::size_t i : order) {
    out.push_back(format_value(row[i]) + ":" + std::to_string(i) + ":" + labels[i]);
  }
  return out;
}

void append_fp32(std::string& out, double value) {
  const float f = static_cast<float>(value);
  std::uint32_t bits = 0;
  std::memcpy(&bits, &f, sizeof bits);
  append_le32(out, bits);
}

}  // namespace

std::string encode_oip_bytes(const std::vector<std::string>& elements) {
  std::string out;
  for (const auto& element : elements) {
    append_le32(out, static_cast<std::uint32_t>(element.size()));
    out += element;
  }
  return out;
}

std::vector<std::string> decode_oip_bytes(std::string_view data, std::size_t most) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while (at < data.size() && out.size() <= most) {
    if (data.size() - at < 4) bad("BYTES binary data ends inside an element's 4-byte length");
    const std::size_t length = read_le32(data, at);
    at += 4;
    if (length > data.size() - at) {
      bad("a BYTES element declares " + std::to_string(length) + " bytes but only " +
          std::to_string(data.size() - at) + " remain");
    }
    out.emplace_back(data.substr(at, length));
    at += length;
  }
  return out;
}

OipInferRequest decode_oip_infer(std::string_view body, std::optional<std::size_t> header_length,
                                 std::size_t max_batch) {
  std::string_view header = body;
  std::string_view binary;
  if (header_length) {
    if (*header_length > body.size()) {
      bad("Inference-Header-Content-Length is " + std::to_string(*header_length) +
          " but the body has " + std::to_string(body.size()) + " bytes");
    }
    header = body.substr(0, *header_length);
    binary = body.substr(*header_length);
  }
  const json request = parse_json_object(std::string(header));
  OipInferRequest out;
  if (request.contains("id")) {
    if (!request["id"].is_string()) bad("\"id\" must be a string");
    out.id = request["id"].get<std::string>();
  }
  if (!request.contains("inputs") || !request["inputs"].is_array()) {
    bad("the request needs \"inputs\": a list with the IMAGE tensor (and optionally OBJECT)");
  }
  std::size_t cursor = 0;
  bool have_image = false;
  bool have_object = false;
  for (const auto& input : request["inputs"]) {
    if (!input.is_object() || !input.contains("name") || !input["name"].is_string()) {
      bad("each input needs a \"name\"");
    }
    const std::string name = input["name"].get<std::string>();
    if (name == kOipImage) {
      if (have_image) bad("input IMAGE is given twice");
      have_image = true;
      const bool binary_input =
          input.contains("parameters") && input["parameters"].contains("binary_data_size");
      for (auto& element : input_elements(input, name, binary, cursor, max_batch)) {
        // JSON has no bytes: there each image is base64; binary data carries it as it is.
        out.images.push_back(binary_input ? std::move(element) : decode_base64(element));
      }
    } else if (name == kOipObject) {
      if (have_object) bad("input OBJECT is given twice");
      have_object = true;
      out.objects = input_elements(input, name, binary, cursor, max_batch);
    } else {
      bad("unknown input '" + name + "' (the inputs are IMAGE and OBJECT)");
    }
  }
  if (cursor != binary.size()) {
    bad(std::to_string(binary.size() - cursor) +
        " bytes follow the JSON header that no input's binary_data_size accounts for");
  }
  if (out.images.empty()) bad("the request needs an IMAGE input with at least one image");
  if (out.images.size() > max_batch) {
    bad("at most " + std::to_string(max_batch) + " images per request");
  }
  if (out.objects.size() > 1 && out.objects.size() != out.images.size()) {
    bad("OBJECT has " + std::to_string(out.objects.size()) + " names for " +
        std::to_string(out.images.size()) + " images: give one, or one per image");
  }
  out.outputs = requested_outputs(request);
  return out;
}

OipBody encode_oip_infer(const ModelInfo& model, const OipInferRequest& request,
                         const std::vector<Recognition>& results) {
  const std::size_t batch = results.size();
  Json outputs = Json::array();
  std::string binary;
  for (const auto& wanted : request.outputs) {
    Json tensor = {{"name", wanted.name}};
    std::string data;  // this tensor's binary form
    Json values = Json::array();
    if (wanted.classification > 0) {
      const std::size_t k = std::min(wanted.classification, model.labels.size());
      std::vector<std::string> strings;
      for (const auto& r : results) {
        for (auto& s : classify(tensor_of(r, wanted.name), model.labels, k)) {
          strings.push_back(std::move(s));
        }
      }
      tensor["shape"] = {batch, k};
      tensor["datatype"] = "BYTES";
      if (wanted.binary) {
        data = encode_oip_bytes(strings);
      } else {
        values = strings;
      }
    } else {
      tensor["shape"] = {batch, model.labels.size()};
      tensor["datatype"] = "FP32";
      for (const auto& r : results) {
        for (double p : tensor_of(r, wanted.name)) {
          if (wanted.binary) {
            append_fp32(data, p);
          } else {
            values.push_back(p);
          }
        }
      }
    }
    if (wanted.binary) {
      tensor["parameters"] = {{"binary_data_size", data.size()}};
      binary += data;
    } else {
      tensor["data"] = values;
    }
    outputs.push_back(tensor);
  }
  Json response = {{"model_name", model.name}, {"model_version", model.version}};
  if (!request.id.empty()) response["id"] = request.id;
  response["outputs"] = outputs;
  OipBody out;
  out.bytes = dump(response);
  const bool any_binary = std::any_of(request.outputs.begin(), request.outputs.end(),
                                      [](const OipRequestedOutput& o) { return o.binary; });
  if (any_binary) {
    out.header_length = out.bytes.size();
    out.bytes += binary;
  }
  return out;
}

Json encode_oip_model_metadata(const ModelInfo& model) {
  Json outputs = Json::array();
  for (const char* name : kOipOutputs) {
    outputs.push_back({{"name", name}, {"datatype", "FP32"}, {"shape", {-1, model.labels.size()}}});
  }
  return {{"name", model.name},
          {"versions", {model.version}},
          {"platform", "grasp-server_" + model.kind},
          {"inputs",
           {{{"name", kOipImage}, {"datatype", "BYTES"}, {"shape", {-1}}},
            {{"name", kOipObject}, {"datatype", "BYTES"}, {"shape", {-1}}}}},
          {"outputs", outputs},
          {"parameters", {{"labels", model.labels}}}};
}

}  // namespace grasp::api
