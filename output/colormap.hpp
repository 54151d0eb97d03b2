#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "output/image.hpp"

namespace stiffmap::output {

// A 256-entry colour map; t in [0, 1] is mapped by linear interpolation between entries (the same
// rule the GPU's linearly filtered 1D texture applies).
struct ColorMap {
  std::string name;
  std::array<Rgb, 256> table{};

  Rgb at(double t) const;
};

enum class ColorMapKind {
  viridis,    // magnitudes: matplotlib's perceptually uniform viridis
  cool_warm,  // signed values: Moreland's diverging cool-warm, grey-white at the centre
};

const ColorMap& viridis();
const ColorMap& cool_warm();
const ColorMap& color_map(ColorMapKind kind);
// "viridis" or "cool-warm" (also "coolwarm"); nullopt for anything else. For command-line options.
std::optional<ColorMapKind> color_map_from_name(std::string_view name);

// Okabe & Ito's colour-blind-safe qualitative palette (8 colours, cycled), for categories and
// line series.
Rgb qualitative_color(int index);

// Light grey used for unreachable cells.
inline constexpr Rgb kUnreachableGrey{211, 211, 211};

}  // namespace stiffmap::output
