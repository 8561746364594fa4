// The built-in font of plot.hpp (internal).
#pragma once

#include <array>
#include <cstdint>

namespace pivot::sim::internal {

// Whether c has a glyph; the rows of c's glyph (of '?' when it has none), bit 4 the leftmost
// column of 5.
[[nodiscard]] bool glyph_present(char c);
[[nodiscard]] const std::array<std::uint8_t, 7>& glyph_rows(char c);

}  // namespace pivot::sim::internal
