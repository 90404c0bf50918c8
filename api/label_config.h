#pragma once

#include <string_view>

#include "label_studio_service.h"

namespace grasp::api {

// Reads a Label Studio label config with an XML parser (pugixml: no entity expansion, no
// recursion on the input's nesting). The <Choices> used is the first whose toName names an
// <Image>, else the first; the image is the one it names, else the first <Image>; tag names match
// without regard to case. An empty config gives the defaults; one that is not XML is
// invalid_input.
LabelConfig parse_label_config(std::string_view xml);

}  // namespace grasp::api
