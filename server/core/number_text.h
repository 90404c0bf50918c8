#pragma once

#include <optional>
#include <string_view>

namespace grasp {

// The finite number `text` is, all of it: "0.25", "-3", "1e-3". Nothing around it (no spaces, no
// unit, no '+'), no hexadecimal, no inf or nan; read the same whatever the C locale says the
// decimal point is. nullopt for anything else.
std::optional<double> finite_number(std::string_view text);

}  // namespace grasp
