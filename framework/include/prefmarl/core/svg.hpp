// Small helpers for writing SVG text by hand (renderings of episodes, plots).
#pragma once

#include <string>

namespace prefmarl {

// A coordinate or length with at most 2 decimals and no trailing zeros ("12.5", "-3").
std::string SvgNumber(double value);
// Text safe inside SVG elements and attribute values (&, <, >, ").
std::string SvgEscape(const std::string& text);
// The i-th colour of a palette of distinguishable colours (cycles).
const char* SvgColour(int index);

}  // namespace prefmarl
